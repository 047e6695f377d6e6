cd /work/main; . .venv/bin/activate
Y="--xla_cpu_experimental_ynn_fusion_type="
for fl in "" "--xla_cpu_use_thunk_runtime=false" "--xla_cpu_multi_thread_eigen=false" "--xla_cpu_use_multi_output_fusion=false" "--xla_cpu_enable_concurrency_optimized_scheduler=true" "--xla_cpu_disable_new_fusion_emitters=true" ""; do
  XLA_FLAGS="$Y $fl" JAX_COMPILATION_CACHE_DIR= timeout 300 python results/issue14/s17/micro/flagsweep.py "$fl" 2>&1 | grep flags || echo "failed $fl"
done
