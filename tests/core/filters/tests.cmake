gimballab_add_gtest(test_filters
  SOURCES
    core/filters/test_filters.cpp
    core/filters/test_registry_metric.cpp
    core/filters/test_broad_trials.cpp
    core/filters/test_offline_smoother.cpp
  LINK gimballab_core_filters gimballab_core_io)
