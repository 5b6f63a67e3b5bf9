#pragma once
// A pseudo-terminal pair for serial-port tests: the test writes to the master, the code under
// test opens the slave as its serial port. Closing the master is a device that goes away.
#include <fcntl.h>
#include <unistd.h>

#include <QByteArray>
#include <QString>
#include <cstdlib>

namespace gimballab::test {

struct PtyPair {
  int master = -1;
  QString slavePath;
  PtyPair() {
    master = ::posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0) return;
    if (::grantpt(master) != 0 || ::unlockpt(master) != 0) {
      ::close(master);
      master = -1;
      return;
    }
    slavePath = QString::fromLocal8Bit(::ptsname(master));
  }
  ~PtyPair() { closeMaster(); }
  PtyPair(const PtyPair&) = delete;
  PtyPair& operator=(const PtyPair&) = delete;
  bool write(const QByteArray& bytes) const {
    return ::write(master, bytes.constData(), static_cast<size_t>(bytes.size())) == bytes.size();
  }
  /// The device goes away: the slave's reader sees the other end closed.
  void closeMaster() {
    if (master >= 0) ::close(master);
    master = -1;
  }
};

}  // namespace gimballab::test
