gimballab_core_module(gimbal
  SOURCES gimbal/gimbal_model.cpp gimbal/motion_timeline.cpp gimbal/imu_model.cpp gimbal/imu_simulator.cpp
    gimbal/gimbal_identification.cpp
  DEPS math)
