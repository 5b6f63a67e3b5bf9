gimballab_core_module(protocols
  SOURCES protocols/protocol.cpp protocols/protocol_simulator.cpp
          protocols/session_engine.cpp protocols/simulated_stream.cpp protocols/engine_step_log.cpp
          protocols/step_log_alignment.cpp
  DEPS math gimbal session calibration)
