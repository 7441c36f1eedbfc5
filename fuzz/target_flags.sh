# Sourced by fuzz/run.sh and tools/fuzz-campaign.sh: fuzz_flags TARGET prints the libFuzzer flags
# of one target (input size limit, token dictionary), the one place they are written.
fuzz_flags() {
  case "$1" in
    fuzz_model_json) echo "-max_len=65536 -dict=fuzz/dict/model.dict" ;;
    fuzz_model_cbor) echo "-max_len=65536" ;;
    fuzz_kernel_spec) echo "-dict=fuzz/dict/kernel_spec.dict" ;;
    fuzz_urdf_chain) echo "-max_len=16384 -dict=fuzz/dict/urdf.dict" ;;
    fuzz_residual_log) echo "-max_len=8192" ;;
    fuzz_mcap) echo "-max_len=16384" ;;
    fuzz_joint_state_cdr) echo "-max_len=1024" ;;
    *) echo "" ;;
  esac
}

# fuzz/lsan.supp: a leak inside urdfdom on URDFs with loops of links (the file says more), for
# every fuzz run and merge of the scripts that source this file.
export LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
