/*
 * A valid shared library that is not a signbot plugin: it includes the header but exports no
 * `signbot_plugin_entry`. For sdk/plugin/tests/plugin_c.rs.
 */
#include "signbot_plugin.h"

SIGNBOT_PLUGIN_EXPORT int not_a_signbot_plugin(void) {
    return SB_KIND_BACKEND;
}
