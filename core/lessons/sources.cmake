gimballab_core_module(lessons
  SOURCES lessons/lesson.cpp lessons/lesson_experiments.cpp
  DEPS math gimbal filters calibration protocols evaluation)
