gimballab_core_module(gimbal
  SOURCES gimbal/gimbal_model.cpp gimbal/motion_timeline.cpp gimbal/imu_model.cpp gimbal/imu_simulator.cpp
  DEPS math)
