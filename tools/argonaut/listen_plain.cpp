// listen without the direction module: no extra options.
#include "listen_hooks.hpp"

namespace argonaut::tools {
void add_listen_extras(CLI::App&, ListenExtras&) {}
}  // namespace argonaut::tools
