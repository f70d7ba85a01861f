/* The fleet plugin's C interface (docs/FLEET.md, "How the bridges run").
 *
 * The fleet bridges (DDS, MQTT, Foxglove) live in a plugin, libargonaut_fleet.so, that the
 * argonaut program loads only when a config has a "fleet" section: Cyclone DDS alone pulls in
 * OpenSSL and iceoryx (a dozen shared libraries), which every other command would otherwise pay
 * for at start-up (issue 13's start-up target). The program links its C++ runtime statically and
 * the plugin dynamically, so nothing C++ crosses this boundary: events, commands and counters
 * cross as JSON text, and no exception does (each call returns a status and an error text).
 *
 * Threads: argonaut_fleet_publish never blocks (each bridge has a bounded queue of its own; a
 * full queue drops the event and counts it). The command callback is called on a bridge's own
 * thread: it must be thread-safe and must not block. */
#ifndef ARGONAUT_FLEET_ABI_H
#define ARGONAUT_FLEET_ABI_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Bumped when a signature or the meaning of the JSON below changes. */
#define ARGONAUT_FLEET_ABI_VERSION 2

#if defined(__GNUC__)
#define ARGONAUT_FLEET_EXPORT __attribute__((visibility("default")))
#else
#define ARGONAUT_FLEET_EXPORT
#endif

typedef struct argonaut_fleet argonaut_fleet;

/** A command from the fleet, as one JSON object (events.hpp, command_to_json), e.g.
 * {"command":"twist","v_m_s":0.2,"omega_rad_s":0,"via":"dds"}. */
typedef void (*argonaut_fleet_command_fn)(void* user, const char* command_json);

/** The plugin's ABI version (ARGONAUT_FLEET_ABI_VERSION when it was built). */
ARGONAUT_FLEET_EXPORT int argonaut_fleet_abi_version(void);

/** Starts the bridges that `fleet_json` (the "fleet" object of robot.json) names, for the robot
 * called `robot`. NULL on failure, with the reason in err (at most err_len bytes, NUL ended). */
ARGONAUT_FLEET_EXPORT argonaut_fleet* argonaut_fleet_open(const char* fleet_json, const char* robot,
                                                          argonaut_fleet_command_fn on_command,
                                                          void* user, char* err, size_t err_len);

/** Queues one event (a line of `argonaut robot --json`, events.hpp event_from_json) for every
 * bridge. Returns 1 when queued, 0 when the line is no fleet event (ignored), -1 when a bridge's
 * queue was full (the event is dropped there and counted). Never blocks. */
ARGONAUT_FLEET_EXPORT int argonaut_fleet_publish(argonaut_fleet* fleet, const char* event_json);

/** The bridges' counters and endpoints as a JSON object ({"dds": {...}, "mqtt": {...}}), into
 * out (NUL ended). Returns the length the full text needs (excluding the NUL). */
ARGONAUT_FLEET_EXPORT size_t argonaut_fleet_counters(const argonaut_fleet* fleet, char* out,
                                                     size_t out_len);

/** Flushes what the bridges have queued (waiting at most linger_s seconds), stops them and frees
 * the fleet. */
ARGONAUT_FLEET_EXPORT void argonaut_fleet_close(argonaut_fleet* fleet, double linger_s);

/** Flushes and stops the bridges as argonaut_fleet_close does, but keeps the fleet, so that
 * argonaut_fleet_counters reads the final counters (what the flush delivered); then call
 * argonaut_fleet_close to free it. Idempotent. */
ARGONAUT_FLEET_EXPORT void argonaut_fleet_stop(argonaut_fleet* fleet, double linger_s);

#ifdef __cplusplus
}
#endif

#endif
