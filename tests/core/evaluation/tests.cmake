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
