gimballab_add_gtest(test_time_stamps
  SOURCES core/timing/test_time_stamps.cpp
  LINK gimballab_core hdf5::hdf5)
