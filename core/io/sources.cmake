gimballab_core_module(io
  SOURCES
    io/file_util.cpp
    io/recording_csv.cpp
    io/broad_reader.cpp
    io/nilspod_reader.cpp
    io/recording_loader.cpp
    io/io_bench.cpp
    io/device_lines.cpp
    io/live_stream.cpp
    io/stream_statistics.cpp
    io/nilspod_ble_codec.cpp
    io/nilspod_ble_transport.cpp
  DEPS math
  LIBS hdf5::hdf5)
