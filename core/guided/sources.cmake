gimballab_core_module(guided
  SOURCES guided/guided_setup.cpp guided/guided_session.cpp guided/source_factory.cpp guided/sensor_logging.cpp
    guided/source_link.cpp
  DEPS math io session calibration gimbal protocols evaluation)
