<?xml version="1.0" encoding="UTF-8"?>
<component type="desktop-application">
  <id>org.gimballab.GimbalLab</id>
  <metadata_license>CC0-1.0</metadata_license>
  <project_license>GPL-3.0-or-later</project_license>
  <name>GimbalLab</name>
  <summary>Calibrate inertial sensors and evaluate orientation filters on a gimbal</summary>
  <description>
    <p>
      GimbalLab is a lab assistant for IMU sessions on a manual 3-axis gimbal (ball bearing,
      outer and inner turning devices with 18° detents). It walks an operator through the
      Ferraris calibration and the orientation-evaluation protocols step by step, records live
      data from serial or UDP devices or imports NilsPod recordings, and computes
      imucal-compatible calibrations and the errors of orientation filters.
    </p>
    <ul>
      <li>Interactive 3D gimbal for teaching, with the kinematic chain and gimbal lock</li>
      <li>Guided sessions with live plots, hold countdowns and crash-safe session files</li>
      <li>Ferraris calibration with automatic sections and graded quality</li>
      <li>Evaluation of gyro integration, Madgwick, Mahony and a VQF-class filter</li>
      <li>Result tables, CSV export and PDF reports; every computation also on the command line</li>
    </ul>
  </description>
  <launchable type="desktop-id">org.gimballab.GimbalLab.desktop</launchable>
  <categories>
    <category>Science</category>
    <category>Engineering</category>
  </categories>
  <keywords>
    <keyword>IMU</keyword>
    <keyword>gimbal</keyword>
    <keyword>calibration</keyword>
    <keyword>orientation</keyword>
  </keywords>
  <provides>
    <binary>gimballab</binary>
    <binary>gimballab-cli</binary>
  </provides>
  <content_rating type="oars-1.1"/>
  <releases>
    <release version="@PROJECT_VERSION@" date="2026-12-16">
      <description>
        <p>First packaged release: installable package, desktop entry, manual pages and shell completion.</p>
      </description>
    </release>
  </releases>
</component>
