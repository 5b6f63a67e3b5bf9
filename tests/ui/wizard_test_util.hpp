#pragma once
/// \file wizard_test_util.hpp
/// What the wizard's device tests share: the wizard set up for one repetition of
/// ferraris-gimbal in a temporary folder, and a free local UDP port for it to listen on.
#include <QHostAddress>
#include <QTemporaryDir>
#include <QUdpSocket>

#include "ui/session_wizard.hpp"

namespace gimballab::test {

/// `w` set up for one repetition of ferraris-gimbal with its sessions and store in `dir`,
/// shown; false when the protocol is unknown.
inline bool setUpFerrarisWizard(ui::SessionWizard& w, const QTemporaryDir& dir) {
  w.setSessionDir(dir.filePath(QStringLiteral("sessions")));
  w.setCalibrationStoreRoot(dir.filePath(QStringLiteral("store")));
  w.setSensorId(QStringLiteral("NilsPodX-6F13"));
  w.setResumePrompt(false);
  w.resize(1500, 950);
  w.show();
  const bool ok = w.setProtocol(QStringLiteral("ferraris-gimbal"));
  w.setRepetitions(1);
  return ok;
}

/// A local UDP port free a moment ago (0 when none could be bound).
inline quint16 freeLocalUdpPort() {
  QUdpSocket probe;
  if (!probe.bind(QHostAddress::LocalHost, 0)) return 0;
  const quint16 port = probe.localPort();
  probe.close();
  return port;
}

}  // namespace gimballab::test
