gimballab_add_gtest(test_io
  SOURCES
    core/io/test_nilspod_reader.cpp
    core/io/test_recording_csv.cpp
    core/io/test_broad_reader.cpp
    core/io/test_recording_loader.cpp
    core/io/test_load_progress.cpp
    core/io/test_device_lines.cpp
    core/io/test_live_stream.cpp
    core/io/test_nilspod_ble.cpp
    core/io/test_nonfinite.cpp
    core/io/test_reader_error_kinds.cpp
  LINK gimballab_core_io hdf5::hdf5)
gimballab_add_gtest(test_bad_input_matrix
  SOURCES core/io/test_bad_input_matrix.cpp
  LINK gimballab_core hdf5::hdf5)
