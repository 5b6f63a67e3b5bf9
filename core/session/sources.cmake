gimballab_core_module(session
  SOURCES session/session_types.cpp session/session_db.cpp session/sample_block.cpp
          session/session_queries.cpp session/session_writer.cpp session/session_reader.cpp
          session/session_scan.cpp
  DEPS math
  LIBS SQLite::SQLite3 Threads::Threads)
