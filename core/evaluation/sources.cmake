gimballab_core_module(evaluation
  SOURCES
    evaluation/static_sections.cpp
    evaluation/step_errors.cpp
    evaluation/aggregation.cpp
    evaluation/evaluation.cpp
    evaluation/evaluation_tables.cpp
    evaluation/allan.cpp
    evaluation/tuning.cpp
    evaluation/bootstrap.cpp
    evaluation/gimbal_calibration.cpp
    evaluation/replay_model.cpp
  DEPS math protocols filters io calibration)
