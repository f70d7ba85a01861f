/* LD_PRELOAD for the DDS tests and bench (docs/FLEET.md, "The network rule"): a bind() to the
 * wildcard address becomes a bind() to loopback. Cyclone DDS 0.10 always binds its unicast
 * receive sockets to INADDR_ANY (ddsi_udp.c: bind_to_any for unicast receive), whatever the
 * configured interface; with this, every socket of a test's processes is on 127.0.0.1, and the
 * tests assert it. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <netinet/in.h>
#include <string.h>
#include <sys/socket.h>

int bind(int fd, const struct sockaddr* addr, socklen_t len) {
  typedef int (*bind_fn)(int, const struct sockaddr*, socklen_t);
  static bind_fn real = NULL;
  if (!real) {
    void* sym = dlsym(RTLD_NEXT, "bind");
    memcpy(&real, &sym, sizeof real);
  }
  if (addr && addr->sa_family == AF_INET && len >= (socklen_t)sizeof(struct sockaddr_in)) {
    struct sockaddr_in in;
    memcpy(&in, addr, sizeof in);
    if (in.sin_addr.s_addr == htonl(INADDR_ANY)) {
      in.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
      return real(fd, (const struct sockaddr*)&in, sizeof in);
    }
  } else if (addr && addr->sa_family == AF_INET6 && len >= (socklen_t)sizeof(struct sockaddr_in6)) {
    struct sockaddr_in6 in6;
    memcpy(&in6, addr, sizeof in6);
    if (memcmp(&in6.sin6_addr, &in6addr_any, sizeof in6addr_any) == 0) {
      in6.sin6_addr = in6addr_loopback;
      return real(fd, (const struct sockaddr*)&in6, sizeof in6);
    }
  }
  return real(fd, addr, len);
}
