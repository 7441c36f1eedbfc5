# Sourced by the chain evidence scripts (basis_evidence.sh, friction_evidence.sh): the 7-link
# chain's data in $work (the training run, seed 1; rows of it the fits do not use, every 8th from
# the second on, "inside"; a held-out run, seed 2, "test") and score LABEL MODEL, which prints
# SMSE and 2-sigma coverage of residual_1 on both. Needs $work, $sim and $evaluate.
# The chain's inputs, joint by joint.
chain_inputs=q_1,q_2,q_3,q_4,q_5,q_6,q_7,dq_1,dq_2,dq_3,dq_4,dq_5,dq_6,dq_7,ddq_1,ddq_2,ddq_3,ddq_4,ddq_5,ddq_6,ddq_7
[ -f "$work/chain.csv" ] || "$sim" chain --seed 1 --out "$work/chain.csv" --urdf-out "$work/chain.urdf"
[ -f "$work/chain_test.csv" ] || "$sim" chain --seed 2 --rows 5000 --out "$work/chain_test.csv"
awk 'NR<=2 || (NR-4)%8==0' "$work/chain.csv" > "$work/chain_inside.csv"
score() {
  for test in inside test; do
    printf '%-34s %-7s ' "$1" "$test"
    "$evaluate" --model "$2" --data "$work/chain_$test.csv" --no-html |
      awk '/^SMSE/ {s=$2} /^coverage 2 sigma \(/ {c=$6} END {print "SMSE " s "  coverage 2 sigma " c " %"}'
  done
}
