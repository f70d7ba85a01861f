/* motor_slave: a Modbus RTU slave (libmodbus) on a serial path that plays a pair of wheel-hub
 * motor drives, the test peer of tools/argonaut/motor_modbus (docs/MOTION.md "Motor drivers").
 *
 * The motors follow their speed set-points with a linear acceleration ramp and integrate 32-bit
 * encoder counters in real time. A command watchdog, as real drives have: a motor whose
 * set-point register was not written for --watchdog-ms ramps to zero by itself, and stays there
 * until the next set-point write.
 *
 * Frames are delimited here (by the length their function code implies, and the CRC); the
 * request itself is answered by libmodbus' modbus_reply() with the unit's register mapping. This
 * is what lets one process answer two unit ids on one line (libmodbus 3.1.6 receives for a
 * single unit id only), as two drives on one RS-485 bus do.
 *
 * Maps (--map):
 *   dual16  one unit U for both motors (a dual-channel drive), holding registers only:
 *           0x2000 control (1 = enabled; anything else: the motors ramp to zero; starts at 0)
 *           0x2010 / 0x2011 left / right set-point, int16, 0.1 rpm
 *           0x2020-21 / 0x2022-23 left / right counter, int32, high word first (FC03)
 *   pair32  units U (left) and U+1 (right), one drive each, always enabled:
 *           holding 0x0100-01 set-point, int32, low word first, 0.01 rpm
 *           input   0x0200-01 counter, int32, low word first (FC04)
 *
 * Status: one line per second on stdout, one on SIGUSR1, and the same line rewritten into
 * --status FILE (atomically, by rename) at most every 20 ms:
 *   t_s= enabled= sp_rpm_l= sp_rpm_r= rpm_l= rpm_r= counts_l= counts_r= fed_l= fed_r= trips=
 *   stop_gap_ms= writes= reads= garbage= other_unit= noise= dropped= resets= cmd_rev_l= cmd_rev_r=
 * (stop_gap_ms: from the last set-point write to both motors standing still, after the latest
 * watchdog trip; garbage: bytes skipped that did not start a valid frame; cmd_rev: the integral
 * of the speed each motor was told to run, in revolutions: with equal ramps up and down, what
 * its counter turns once it is at rest again.)
 * Signals: SIGHUP resets the drives as a power cycle does (counters to 0, disabled,
 * set-points zero, motors at rest); SIGSTOP/SIGCONT make it deaf and back (on SIGCONT the requests
 * that queued up meanwhile are discarded, as a drive that was busy never saw them);
 * SIGTERM/SIGINT exit 0.
 * Exit codes: 0 ok, 1 the port cannot be opened, 2 usage. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <modbus.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

enum { DUAL16, PAIR32 };

typedef struct {
  double sp_rpm;    /* set-point from the registers */
  double rpm;       /* actual speed */
  double counts;    /* integrated counter (wraps on output) */
  double last_write_s;
  int fed;          /* set-point written within the watchdog */
  double cmd_rev;   /* integral of the effective target (rev): what the motor was told to turn */
} motor_t;

static volatile sig_atomic_t g_quit = 0, g_report = 0, g_reset = 0, g_resumed = 0;
static void on_quit(int s) { (void)s; g_quit = 1; }
static void on_usr1(int s) { (void)s; g_report = 1; }
static void on_hup(int s) { (void)s; g_reset = 1; }
static void on_cont(int s) { (void)s; g_resumed = 1; }

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static uint16_t crc16(const uint8_t* p, size_t n) {
  uint16_t crc = 0xFFFF;
  for (size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int b = 0; b < 8; ++b) crc = (crc & 1) ? (uint16_t)((crc >> 1) ^ 0xA001) : (uint16_t)(crc >> 1);
  }
  return crc;
}

/* --- configuration and state --- */
static int g_map = DUAL16, g_unit = 1, g_quiet = 0;
static double g_watchdog_s = 0.3, g_accel_rpm_s = 600, g_cpr = 4096, g_start = 0;
static long g_noise_every = 0, g_drop_every = 0;
static const char* g_status = NULL;
static motor_t g_m[2];
static int g_enabled = 0;
static unsigned long g_trips = 0, g_writes = 0, g_reads = 0, g_garbage = 0, g_other = 0,
                     g_noise = 0, g_dropped = 0, g_resets = 0, g_replies = 0;
static double g_t0 = 0, g_stop_gap_ms = -1, g_trip_write_s = -1;
static modbus_mapping_t* g_mb[2]; /* dual16: [0] only; pair32: one per unit */

/* Register addresses of the maps. */
#define D_CONTROL 0x2000
#define D_SP 0x2010
#define D_ENC 0x2020
#define P_SP 0x0100
#define P_ENC 0x0200

static double effective_target(const motor_t* m) {
  if (!m->fed) return 0;
  if (g_map == DUAL16 && !g_enabled) return 0;
  return m->sp_rpm;
}

/* Advances one motor by dt with its target held: ramp at g_accel, counts integrate exactly.
 * Returns how far into the step the motor reached its target (dt if it did not). */
static double advance(motor_t* m, double dt) {
  if (dt <= 0) return 0;
  const double target = effective_target(m);
  m->cmd_rev += target * dt / 60;
  const double diff = target - m->rpm, need = fabs(diff) / g_accel_rpm_s;
  const double ramp = need < dt ? need : dt;
  const double dir = diff >= 0 ? 1 : -1;
  const double end_ramp_rpm = m->rpm + dir * g_accel_rpm_s * ramp;
  double rev = (m->rpm + end_ramp_rpm) / 2 * ramp / 60;
  m->rpm = ramp < dt ? target : end_ramp_rpm;
  rev += m->rpm * (dt - ramp) / 60;
  m->counts += rev * g_cpr;
  return ramp;
}

static double g_last_s = 0;
/* Physics up to t, splitting at each watchdog expiry so a trip happens at its exact time. */
static void update(double t) {
  for (;;) {
    double next = t;
    int which = -1;
    for (int i = 0; i < 2; ++i)
      if (g_m[i].fed && g_m[i].last_write_s + g_watchdog_s < next) {
        next = g_m[i].last_write_s + g_watchdog_s;
        which = i;
      }
    if (next < g_last_s) next = g_last_s;
    const double before = fabs(g_m[0].rpm) + fabs(g_m[1].rpm);
    const double r0 = advance(&g_m[0], next - g_last_s), r1 = advance(&g_m[1], next - g_last_s);
    /* both motors came to rest after a trip: how long after the last write (exact, from the
     * ramp, not from when this loop happened to run) */
    if (g_trip_write_s >= 0 && g_m[0].rpm == 0 && g_m[1].rpm == 0) {
      const double rest = before > 0 ? g_last_s + fmax(r0, r1) : g_last_s;
      g_stop_gap_ms = (fmax(rest, g_trip_write_s + g_watchdog_s) - g_trip_write_s) * 1000;
      g_trip_write_s = -1;
    }
    g_last_s = next;
    if (which < 0) break;
    g_m[which].fed = 0;
    ++g_trips;
    g_trip_write_s = g_m[which].last_write_s;
  }
}

static int32_t counter(const motor_t* m) {
  const double c = floor(m->counts);
  const double wrapped = fmod(c, 4294967296.0);
  uint32_t u = (uint32_t)(int64_t)(wrapped < 0 ? wrapped + 4294967296.0 : wrapped);
  return (int32_t)u;
}

static void publish_counters(void) {
  for (int i = 0; i < 2; ++i) {
    const uint32_t u = (uint32_t)counter(&g_m[i]);
    const uint16_t hi = (uint16_t)(u >> 16), lo = (uint16_t)(u & 0xFFFF);
    if (g_map == DUAL16) {
      g_mb[0]->tab_registers[D_ENC - D_CONTROL + 2 * i] = hi;
      g_mb[0]->tab_registers[D_ENC - D_CONTROL + 2 * i + 1] = lo;
    } else {
      g_mb[i]->tab_input_registers[0] = lo;
      g_mb[i]->tab_input_registers[1] = hi;
    }
  }
}

static void read_setpoints(void) {
  for (int i = 0; i < 2; ++i) {
    if (g_map == DUAL16) {
      g_m[i].sp_rpm = 0.1 * (int16_t)g_mb[0]->tab_registers[D_SP - D_CONTROL + i];
    } else {
      const uint16_t* r = g_mb[i]->tab_registers;
      g_m[i].sp_rpm = 0.01 * (int32_t)((uint32_t)r[1] << 16 | r[0]);
    }
  }
  if (g_map == DUAL16) g_enabled = g_mb[0]->tab_registers[0] == 1;
}

static void power_cycle(void) {
  for (int i = 0; i < 2; ++i) {
    g_m[i].counts = 0;
    g_m[i].rpm = 0;
    g_m[i].sp_rpm = 0;
    g_m[i].fed = 0;
  }
  for (int u = 0; u < (g_map == DUAL16 ? 1 : 2); ++u) {
    for (int k = 0; k < g_mb[u]->nb_registers; ++k) g_mb[u]->tab_registers[k] = 0;
  }
  g_enabled = 0;
  ++g_resets;
}

static void format_status(char* buf, size_t n, double t) {
  snprintf(buf, n,
           "t_s=%.3f enabled=%d sp_rpm_l=%.2f sp_rpm_r=%.2f rpm_l=%.3f rpm_r=%.3f counts_l=%d "
           "counts_r=%d fed_l=%d fed_r=%d trips=%lu stop_gap_ms=%.1f writes=%lu reads=%lu "
           "garbage=%lu other_unit=%lu noise=%lu dropped=%lu resets=%lu cmd_rev_l=%.6f "
           "cmd_rev_r=%.6f\n",
           t - g_t0, g_map == DUAL16 ? g_enabled : 1, g_m[0].sp_rpm, g_m[1].sp_rpm, g_m[0].rpm,
           g_m[1].rpm, counter(&g_m[0]), counter(&g_m[1]), g_m[0].fed, g_m[1].fed, g_trips,
           g_stop_gap_ms, g_writes, g_reads, g_garbage, g_other, g_noise, g_dropped, g_resets,
           g_m[0].cmd_rev, g_m[1].cmd_rev);
}

static void write_status_file(const char* line) {
  if (!g_status) return;
  char tmp[4096];
  snprintf(tmp, sizeof tmp, "%s.tmp", g_status);
  FILE* f = fopen(tmp, "w");
  if (!f) return;
  fputs(line, f);
  fclose(f);
  rename(tmp, g_status);
}

/* Which mapping serves `unit`, or -1. */
static int mapping_of(int unit) {
  if (g_map == DUAL16) return unit == g_unit ? 0 : -1;
  if (unit == g_unit) return 0;
  if (unit == g_unit + 1) return 1;
  return -1;
}

static void handle(modbus_t* ctx, int fd, const uint8_t* req, int len) {
  const int unit = req[0], fc = req[1];
  const int m = mapping_of(unit);
  if (m < 0) {
    ++g_other;
    return;
  }
  const int addr = req[2] << 8 | req[3];
  const int count = (fc == 0x06) ? 1 : (req[4] << 8 | req[5]);
  const double t = now_s();
  update(t);
  if (fc == 0x03 || fc == 0x04) {
    ++g_reads;
    publish_counters();
    if (g_drop_every > 0 && (++g_replies % (unsigned long)g_drop_every) == 0) {
      /* a mangled answer: right unit and function, wrong CRC; the master must time out */
      const uint8_t junk[5] = {(uint8_t)unit, (uint8_t)fc, 0x04, 0x12, 0x34};
      if (write(fd, junk, sizeof junk) < 0) perror("motor_slave: write");
      ++g_dropped;
      return;
    }
  }
  static unsigned long answers = 0;
  if (g_noise_every > 0 && (++answers % (unsigned long)g_noise_every) == 0) {
    /* bytes glued in front of the answer, no silence between: the master must scan past them */
    const uint8_t noise[3] = {0xFF, 0x00, 0x55};
    if (write(fd, noise, sizeof noise) < 0) perror("motor_slave: write");
    ++g_noise;
  }
  modbus_reply(ctx, req, len, g_mb[m]);
  if (fc == 0x06 || fc == 0x10) {
    const int start = g_mb[m]->start_registers, end = start + g_mb[m]->nb_registers;
    if (addr < start || addr + count > end) return; /* answered with an exception */
    ++g_writes;
    read_setpoints();
    for (int i = 0; i < 2; ++i) {
      const int sp = g_map == DUAL16 ? D_SP + i : P_SP;
      const int words = g_map == DUAL16 ? 1 : 2;
      if ((g_map == PAIR32 && m != i) || addr >= sp + words || addr + count <= sp) continue;
      g_m[i].fed = 1;
      g_m[i].last_write_s = t;
    }
  }
}

/* Takes complete frames from the front of buf; returns bytes consumed. */
static size_t parse(modbus_t* ctx, int fd, uint8_t* buf, size_t len, int silent) {
  size_t used = 0;
  while (len - used >= 4) {
    const uint8_t* p = buf + used;
    const int fc = p[1];
    size_t need = 0;
    if (fc == 0x03 || fc == 0x04 || fc == 0x06)
      need = 8;
    else if (fc == 0x10)
      need = len - used >= 7 ? 9 + (size_t)p[6] : 0;
    else {
      ++g_garbage;
      ++used;
      continue;
    }
    if (need == 0 || len - used < need) {
      if (!silent) break; /* wait for the rest */
      ++g_garbage;          /* the line fell silent mid-frame: skip a byte, look again */
      ++used;
      continue;
    }
    const uint16_t crc = (uint16_t)(p[need - 2] | p[need - 1] << 8);
    if (crc16(p, need - 2) != crc) {
      ++g_garbage;
      ++used;
      continue;
    }
    handle(ctx, fd, p, (int)need);
    used += need;
  }
  if (silent && len - used < 4) {
    g_garbage += len - used;
    used = len;
  }
  return used;
}

static void usage(void) {
  fprintf(stderr,
          "usage: motor_slave --path TTY [--baud 115200] [--unit 1] [--map dual16|pair32]\n"
          "         [--watchdog-ms 300] [--accel-rpm-s 600] [--cpr 4096] [--encoder-start N]\n"
          "         [--status FILE] [--noise-every N] [--drop-every N] [--quiet]\n");
}

static int parse_number(const char* s, double lo, double hi, double* out) {
  char* end = NULL;
  errno = 0;
  const double v = strtod(s, &end);
  if (errno || end == s || *end || !(v >= lo && v <= hi)) return 0;
  *out = v;
  return 1;
}

int main(int argc, char** argv) {
  const char* path = NULL;
  double baud = 115200, v = 0;
  static const struct option opts[] = {
      {"path", 1, 0, 'p'},        {"baud", 1, 0, 'b'},  {"unit", 1, 0, 'u'},
      {"map", 1, 0, 'm'},         {"watchdog-ms", 1, 0, 'w'},
      {"accel-rpm-s", 1, 0, 'a'}, {"cpr", 1, 0, 'c'},   {"encoder-start", 1, 0, 'e'},
      {"status", 1, 0, 's'},      {"noise-every", 1, 0, 'n'},
      {"drop-every", 1, 0, 'd'},  {"quiet", 0, 0, 'q'}, {0, 0, 0, 0}};
  int c;
  while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
    int ok = 1;
    switch (c) {
      case 'p': path = optarg; break;
      case 'b': ok = parse_number(optarg, 1200, 4000000, &baud); break;
      case 'u': ok = parse_number(optarg, 1, 246, &v); g_unit = (int)v; break;
      case 'm':
        if (!strcmp(optarg, "dual16")) g_map = DUAL16;
        else if (!strcmp(optarg, "pair32")) g_map = PAIR32;
        else ok = 0;
        break;
      case 'w': ok = parse_number(optarg, 1, 60000, &v); g_watchdog_s = v / 1000; break;
      case 'a': ok = parse_number(optarg, 1, 1e6, &g_accel_rpm_s); break;
      case 'c': ok = parse_number(optarg, 1, 1e7, &g_cpr); break;
      case 'e': ok = parse_number(optarg, -2147483648.0, 2147483647.0, &g_start); break;
      case 's': g_status = optarg; break;
      case 'n': ok = parse_number(optarg, 0, 1e9, &v); g_noise_every = (long)v; break;
      case 'd': ok = parse_number(optarg, 0, 1e9, &v); g_drop_every = (long)v; break;
      case 'q': g_quiet = 1; break;
      default: ok = 0;
    }
    if (!ok) {
      usage();
      return 2;
    }
  }
  if (!path || optind != argc) {
    usage();
    return 2;
  }
  modbus_t* ctx = modbus_new_rtu(path, (int)baud, 'N', 8, 1);
  if (!ctx || modbus_set_slave(ctx, g_unit) != 0 || modbus_connect(ctx) != 0) {
    fprintf(stderr, "motor_slave: cannot open %s: %s\n", path, modbus_strerror(errno));
    if (ctx) modbus_free(ctx);
    return 1;
  }
  if (g_map == DUAL16) {
    g_mb[0] = modbus_mapping_new_start_address(0, 0, 0, 0, D_CONTROL, 0x24, 0, 0);
  } else {
    for (int i = 0; i < 2; ++i) g_mb[i] = modbus_mapping_new_start_address(0, 0, 0, 0, P_SP, 2, P_ENC, 2);
  }
  for (int i = 0; i < 2; ++i) {
    g_m[i].counts = g_start;
  }
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_quit;
  sigaction(SIGTERM, &sa, NULL);
  sigaction(SIGINT, &sa, NULL);
  sa.sa_handler = on_usr1;
  sigaction(SIGUSR1, &sa, NULL);
  sa.sa_handler = on_hup;
  sigaction(SIGHUP, &sa, NULL);
  sa.sa_handler = on_cont;
  sigaction(SIGCONT, &sa, NULL);
  const int fd = modbus_get_socket(ctx);
  g_t0 = g_last_s = now_s();
  uint8_t buf[1024];
  size_t len = 0;
  double last_rx = g_t0, last_line = g_t0, last_file = 0;
  /* silence that ends a frame: 3.5 characters, but at least 5 ms on a pty (no real timing) */
  const double t35 = fmax(3.5 * 11 / baud, 0.005);
  char line[512];
  while (!g_quit) {
    fd_set rd;
    FD_ZERO(&rd);
    FD_SET(fd, &rd);
    struct timeval tv = {0, 2000};
    const int rc = select(fd + 1, &rd, NULL, NULL, &tv);
    const double t = now_s();
    if (g_resumed) {
      g_resumed = 0;
      tcflush(fd, TCIFLUSH);
      len = 0;
    }
    if (g_reset) {
      g_reset = 0;
      update(t);
      power_cycle();
    }
    if (rc > 0 && FD_ISSET(fd, &rd)) {
      const ssize_t n = read(fd, buf + len, sizeof buf - len);
      if (n > 0) {
        len += (size_t)n;
        last_rx = t;
      }
    }
    if (len > 0) {
      const size_t used = parse(ctx, fd, buf, len, t - last_rx > t35);
      memmove(buf, buf + used, len - used);
      len -= used;
      if (len == sizeof buf) { /* only garbage fills a buffer this big */
        g_garbage += len;
        len = 0;
      }
    }
    update(now_s());
    const double t2 = now_s();
    if (g_report || t2 - last_line >= 1.0 || (g_status && t2 - last_file >= 0.02)) {
      format_status(line, sizeof line, t2);
      if (g_status && t2 - last_file >= 0.02) {
        write_status_file(line);
        last_file = t2;
      }
      if (g_report || t2 - last_line >= 1.0) {
        if (!g_quiet || g_report) {
          fputs(line, stdout);
          fflush(stdout);
        }
        g_report = 0;
        last_line = t2;
      }
    }
  }
  format_status(line, sizeof line, now_s());
  write_status_file(line);
  for (int i = 0; i < 2; ++i)
    if (g_mb[i]) modbus_mapping_free(g_mb[i]);
  modbus_close(ctx);
  modbus_free(ctx);
  return 0;
}
