gimballab_add_gtest(test_evaluation
  SOURCES core/evaluation/test_static_sections.cpp core/evaluation/test_step_errors.cpp
          core/evaluation/test_evaluation.cpp
  LINK gimballab_core_evaluation)
gimballab_add_gtest(test_result_table
  SOURCES core/evaluation/test_result_table.cpp
  LINK gimballab_core_evaluation)
gimballab_add_gtest(test_replay_model
  SOURCES core/evaluation/test_replay_model.cpp
  LINK gimballab_core_evaluation)
# Noise analysis (Allan deviation) and the bootstrap intervals of the evaluation tables.
gimballab_add_gtest(test_allan_bootstrap
  SOURCES core/evaluation/test_allan.cpp core/evaluation/test_bootstrap.cpp
  LINK gimballab_core_evaluation)
