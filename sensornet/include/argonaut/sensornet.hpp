// Umbrella header of sensornet (DESIGN.md section 3): media, framing, reliability, routing and
// publish/subscribe over one Boost.Asio io_context.
#pragma once

#include "argonaut/sensornet/clock.hpp"
#include "argonaut/sensornet/cobs.hpp"
#include "argonaut/sensornet/crc.hpp"
#include "argonaut/sensornet/errc.hpp"
#include "argonaut/sensornet/frame.hpp"
#include "argonaut/sensornet/link.hpp"
#include "argonaut/sensornet/loopback.hpp"
#include "argonaut/sensornet/node.hpp"
#include "argonaut/sensornet/serial.hpp"
#include "argonaut/sensornet/fault.hpp"
#include "argonaut/sensornet/modbus.hpp"
#include "argonaut/sensornet/star.hpp"
#include "argonaut/sensornet/can.hpp"
