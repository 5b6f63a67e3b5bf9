gimballab_core_module(filters
  SOURCES
    filters/filter_common.cpp
    filters/gyro_integrator.cpp
    filters/madgwick.cpp
    filters/mahony.cpp
    filters/vqf.cpp
    filters/offline_smoother.cpp
    filters/filter_registry.cpp
    filters/broad_metric.cpp
    filters/filter_speed.cpp
  DEPS math)
