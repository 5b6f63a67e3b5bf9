gimballab_add_gtest(test_session
  SOURCES core/session/test_session_roundtrip.cpp core/session/test_session_files.cpp
          core/session/test_session_crash.cpp
  LINK gimballab_core_session SQLite::SQLite3)
