# Tests that need a real Slurm scheduler: each starts its own one-node cluster (cluster.sh) and
# skips (77) where the Slurm packages are not installed.
add_test(NAME slurm_cluster COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_cluster.sh)
set_tests_properties(slurm_cluster PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS slurm)
add_test(NAME slurm_sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep.sh $<TARGET_FILE:armsim>
  ${PROJECT_SOURCE_DIR}/tests/data/sweep_small.toml)
set_tests_properties(slurm_sweep PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 240 LABELS slurm)
