#pragma once
/// \file ble_transport_qt.hpp
/// The Bluetooth LE transport of core/io/nilspod_ble_transport.hpp on Qt Bluetooth
/// (QBluetoothDeviceDiscoveryAgent, QLowEnergyController, QLowEnergyService). Its calls block
/// in a local event loop for at most their timeout, so they must run on a thread with a Qt
/// event dispatcher (the GUI thread; the sources are read there from a timer).
///
/// Built only when Qt Bluetooth is found (Debian: qt6-connectivity-dev); without it
/// registerBluetoothTransport() returns false and "ble:ADDRESS" sources say that Bluetooth LE
/// is not available in this build.

namespace gimballab::ui {

/// Registers the Qt Bluetooth transport as core's transport factory. False when this build has
/// no Qt Bluetooth.
bool registerBluetoothTransport();

}  // namespace gimballab::ui
