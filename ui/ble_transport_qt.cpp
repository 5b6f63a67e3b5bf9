#include "ui/ble_transport_qt.hpp"

#include "core/io/nilspod_ble_transport.hpp"

#ifdef GIMBALLAB_HAVE_BLUETOOTH
#include <QBluetoothAddress>
#include <QBluetoothDeviceDiscoveryAgent>
#include <QBluetoothDeviceInfo>
#include <QBluetoothUuid>
#include <QEventLoop>
#include <QLowEnergyController>
#include <QLowEnergyService>
#include <QPointer>
#include <QTimer>
#include <algorithm>
#include <map>
#include <memory>
#endif

namespace gimballab::ui {

#ifdef GIMBALLAB_HAVE_BLUETOOTH

namespace {

namespace ble = core::io::nilspod_ble;
using core::ErrorKind;
using core::Result;

QString q(std::string_view s) { return QString::fromUtf8(s.data(), static_cast<qsizetype>(s.size())); }

/// Runs a local event loop until `done()` or `timeout_s`.
template <class Done>
bool waitFor(Done done, double timeout_s) {
  if (done()) return true;
  QEventLoop loop;
  QTimer timer;
  timer.setSingleShot(true);
  QObject::connect(&timer, &QTimer::timeout, &loop, &QEventLoop::quit);
  QTimer poll;  // the signals quit the loop through `done`, checked every 5 ms
  QObject::connect(&poll, &QTimer::timeout, &loop, [&] {
    if (done()) loop.quit();
  });
  timer.start(static_cast<int>(timeout_s * 1000.0));
  poll.start(5);
  loop.exec();
  return done();
}

class QtBleTransport final : public ble::Transport {
 public:
  ~QtBleTransport() override { disconnect(); }

  Result<std::vector<ble::Advertisement>> scan(double timeout_s) override {
    QBluetoothDeviceDiscoveryAgent agent;
    agent.setLowEnergyDiscoveryTimeout(static_cast<int>(timeout_s * 1000.0));
    bool finished = false;
    QString error;
    QObject::connect(&agent, &QBluetoothDeviceDiscoveryAgent::finished, [&] { finished = true; });
    QObject::connect(&agent, &QBluetoothDeviceDiscoveryAgent::errorOccurred, [&](QBluetoothDeviceDiscoveryAgent::Error) {
      error = agent.errorString();
      finished = true;
    });
    agent.start(QBluetoothDeviceDiscoveryAgent::LowEnergyMethod);
    waitFor([&] { return finished; }, timeout_s + 2.0);
    if (!error.isEmpty())
      return core::fail(ErrorKind::Device, "Bluetooth LE scan: " + error.toStdString() +
                                               " (is there a Bluetooth adapter, switched on, and may this user use it?)");
    std::vector<ble::Advertisement> out;
    for (const auto& d : agent.discoveredDevices()) {
      if (!(d.coreConfigurations() & QBluetoothDeviceInfo::LowEnergyCoreConfiguration)) continue;
      m_seen[d.address().toString().toStdString()] = d;
      out.push_back({d.address().toString().toStdString(), d.name().toStdString(), d.rssi()});
    }
    return out;
  }

  Result<void> connect(const std::string& address, double timeout_s) override {
    disconnect();
    QBluetoothDeviceInfo info;
    if (auto it = m_seen.find(address); it != m_seen.end())
      info = it->second;
    else
      info = QBluetoothDeviceInfo(QBluetoothAddress(q(address)), QString(), 0);
    info.setCoreConfigurations(QBluetoothDeviceInfo::LowEnergyCoreConfiguration);
    m_ctl.reset(QLowEnergyController::createCentral(info));
    bool discovered = false;
    QString error;
    QObject::connect(m_ctl.get(), &QLowEnergyController::connected, m_ctl.get(), [this] { m_ctl->discoverServices(); });
    // These two point at locals: disconnected again before returning.
    const auto onFound = QObject::connect(m_ctl.get(), &QLowEnergyController::discoveryFinished, m_ctl.get(), [&] { discovered = true; });
    const auto onError = QObject::connect(m_ctl.get(), &QLowEnergyController::errorOccurred, m_ctl.get(),
                                          [&](QLowEnergyController::Error) { error = m_ctl->errorString(); });
    QObject::connect(m_ctl.get(), &QLowEnergyController::disconnected, m_ctl.get(), [this] { m_lost = true; });
    m_lost = false;
    m_ctl->connectToDevice();
    const bool up = waitFor([&] { return discovered || !error.isEmpty(); }, timeout_s);
    QObject::disconnect(onFound);
    QObject::disconnect(onError);
    if (!up || !error.isEmpty()) {
      const std::string why = error.isEmpty() ? "no answer within " + std::to_string(static_cast<int>(timeout_s)) + " s" : error.toStdString();
      m_ctl.reset();
      return core::fail(ErrorKind::Device, "ble " + address + ": cannot connect (" + why + ")", {address, {}, {}, {}});
    }
    m_address = address;
    // The details (characteristics) of the services the NilsPod flow uses (Device Information:
    // the firmware revision).
    for (const auto uuid : {ble::kStreamingService, ble::kConfigurationService, ble::kDeviceInformationService}) {
      std::unique_ptr<QLowEnergyService> svc(m_ctl->createServiceObject(QBluetoothUuid(q(uuid))));
      if (!svc) continue;
      QLowEnergyService* s = svc.get();
      QObject::connect(s, &QLowEnergyService::characteristicChanged, s,
                       [this](const QLowEnergyCharacteristic& c, const QByteArray& v) {
                         m_pending.push_back({c.uuid().toString(QUuid::WithoutBraces).toLower().toStdString(),
                                              ble::Bytes(v.begin(), v.end())});
                       });
      s->discoverDetails();
      waitFor([s] { return s->state() == QLowEnergyService::RemoteServiceDiscovered; }, timeout_s);
      m_services[std::string(uuid)] = std::move(svc);
    }
    return {};
  }

  std::vector<std::string> services() const override {
    std::vector<std::string> out;
    if (!m_ctl) return out;
    for (const auto& u : m_ctl->services()) out.push_back(u.toString(QUuid::WithoutBraces).toLower().toStdString());
    return out;
  }

  Result<ble::Bytes> read(std::string_view service, std::string_view ch, double timeout_s) override {
    auto c = characteristic(service, ch);
    if (!c) return std::unexpected(c.error());
    QLowEnergyService* s = c->first;
    bool done = false;
    QByteArray value;
    auto a = QObject::connect(s, &QLowEnergyService::characteristicRead, s,
                              [&](const QLowEnergyCharacteristic& r, const QByteArray& v) {
                                if (r.uuid() == c->second.uuid()) {
                                  value = v;
                                  done = true;
                                }
                              });
    s->readCharacteristic(c->second);
    const bool ok = waitFor([&] { return done; }, timeout_s);
    QObject::disconnect(a);
    if (!ok)
      return core::fail(ErrorKind::Device, "ble " + m_address + ": reading " + std::string(ch) + " timed out", {m_address, {}, std::string(ch), {}});
    return ble::Bytes(value.begin(), value.end());
  }

  Result<void> write(std::string_view service, std::string_view ch, const ble::Bytes& value) override {
    auto c = characteristic(service, ch);
    if (!c) return std::unexpected(c.error());
    const auto mode = (c->second.properties() & QLowEnergyCharacteristic::WriteNoResponse) ? QLowEnergyService::WriteWithoutResponse
                                                                                            : QLowEnergyService::WriteWithResponse;
    c->first->writeCharacteristic(c->second, QByteArray(reinterpret_cast<const char*>(value.data()), static_cast<qsizetype>(value.size())), mode);
    return {};
  }

  Result<void> subscribe(std::string_view service, std::string_view ch) override {
    auto c = characteristic(service, ch);
    if (!c) return std::unexpected(c.error());
    const auto cccd = c->second.descriptor(QBluetoothUuid::DescriptorType::ClientCharacteristicConfiguration);
    if (!cccd.isValid())
      return core::fail(ErrorKind::Device, "ble " + m_address + ": " + std::string(ch) + " cannot notify", {m_address, {}, std::string(ch), {}});
    c->first->writeDescriptor(cccd, QLowEnergyCharacteristic::CCCDEnableNotification);
    return {};
  }

  Result<std::vector<ble::Notification>> wait(double max_wait_s) override {
    if (!m_ctl || m_lost)
      return core::fail(ErrorKind::Device, "ble " + m_address + ": the connection was lost", {m_address, {}, {}, {}});
    waitFor([this] { return !m_pending.empty() || m_lost; }, max_wait_s);
    return std::exchange(m_pending, {});
  }

  void disconnect() override {
    m_services.clear();
    if (m_ctl) m_ctl->disconnectFromDevice();
    m_ctl.reset();
  }

  bool connected() const override { return m_ctl && !m_lost && m_ctl->state() != QLowEnergyController::UnconnectedState; }

  // Qt 6 has QLowEnergyController::mtu() and the signal mtuChanged(), but no way for a central
  // to ask for an MTU: on Linux BlueZ exchanges the MTU itself when the link comes up.
  int mtu() const override {
    const int m = m_ctl ? m_ctl->mtu() : -1;
    return m > 0 ? m : ble::kDefaultMtu;
  }

  Result<int> requestMtu(int, double timeout_s) override {
    if (!m_ctl) return core::fail(ErrorKind::State, "ble: not connected");
    // The exchange may still be under way right after the connect: give it a moment.
    if (mtu() <= ble::kDefaultMtu) {
      const int before = mtu();
      waitFor([&] { return mtu() != before || m_lost; }, std::min(timeout_s, 0.5));
    }
    return mtu();
  }

 private:
  Result<std::pair<QLowEnergyService*, QLowEnergyCharacteristic>> characteristic(std::string_view service, std::string_view ch) {
    if (!m_ctl) return core::fail(ErrorKind::State, "ble: not connected");
    const auto it = m_services.find(std::string(service));
    if (it == m_services.end())
      return core::fail(ErrorKind::Device, "ble " + m_address + ": service " + std::string(service) + " not found", {m_address, {}, "service", {}});
    const auto c = it->second->characteristic(QBluetoothUuid(q(ch)));
    if (!c.isValid())
      return core::fail(ErrorKind::Device, "ble " + m_address + ": characteristic " + std::string(ch) + " not found",
                        {m_address, {}, "characteristic", {}});
    return std::pair{it->second.get(), c};
  }

  std::map<std::string, QBluetoothDeviceInfo> m_seen;
  std::unique_ptr<QLowEnergyController> m_ctl;
  std::map<std::string, std::unique_ptr<QLowEnergyService>> m_services;
  std::vector<ble::Notification> m_pending;
  std::string m_address;
  bool m_lost = false;
};

}  // namespace

bool registerBluetoothTransport() {
  core::io::nilspod_ble::setTransportFactory([] { return std::make_unique<QtBleTransport>(); });
  return true;
}

#else

bool registerBluetoothTransport() { return false; }

#endif

}  // namespace gimballab::ui
