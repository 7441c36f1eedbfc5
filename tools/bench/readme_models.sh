# The benchmarks page's planar2 model, for the bench scripts (sourced): 500 of planar2.csv's 2000 rows
# (one every 80 ms of the excitation), Matern 5/2 ARD, ceres:bfgs with one restart, as measured
# (docs/benchmarks.md, "Closed loop").
#   readme_planar2_rows ROOT WORK   writes WORK/planar2_500.csv and sets the array readme_planar2
#                                   to gp-fit's flags for it (add --out and any others)
readme_planar2_rows() {
  awk 'NR<=2 || (NR-3)%4==0' "$1/datasets/planar2.csv" > "$2/planar2_500.csv"
  readme_planar2=(--data "$2/planar2_500.csv" --inputs q_1,q_2,dq_1,dq_2,ddq_1,ddq_2 --outputs residual_1,residual_2
                  --kernel matern52_ard --optimizer ceres:bfgs --restarts 1 --quiet)
}
