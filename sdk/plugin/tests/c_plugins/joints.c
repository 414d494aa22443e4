/*
 * A physics backend written in C against the generated header, for sdk/plugin/tests/plugin_c.rs.
 *
 * Its world is N independent unit-mass 1-DoF joints bolted to the world (q'' = tau), one per
 * actuator of the spec. The SDK's actuation law is applied here, in C:
 *   tau = clip(s_p kp (q* - q) - s_d kd q' + tau_ff, +-limit)   (PD command)
 *   tau = clip(tau_cmd, +-limit)                                  (torque command)
 * and held over the step, which is integrated exactly: q += q' dt + tau dt^2 / 2, q' += tau dt.
 * Link 0 is the base at the origin; link i+1 sits at (i+1, 0, 0), turned about z by q_i.
 *
 * The spec JSON is parsed minimally: dt, floating_base, the actuators' kp/kd/torque_limit,
 * initial_q, initial_v, and the option "diverge_at" (seconds): the step that would pass that time
 * fails with SB_ERR_DIVERGED and value = the world's time.
 *
 * Compile-time variants (-D) make the broken plugins of the failure tests:
 *   SBT_NAME="..."        plugin name (default "c-joints")
 *   SBT_MAGIC=0x...       descriptor magic (default SB_MAGIC)
 *   SBT_ABI_MAJOR=n       descriptor ABI major (default SB_ABI_MAJOR)
 *   SBT_OLD_WORLD_TABLE   a world table that ends before `link_poses`, as an older minor's would
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "signbot_plugin.h"

#ifndef SBT_NAME
#define SBT_NAME "c-joints"
#endif
#ifndef SBT_MAGIC
#define SBT_MAGIC SB_MAGIC
#endif
#ifndef SBT_ABI_MAJOR
#define SBT_ABI_MAJOR SB_ABI_MAJOR
#endif

#define SBT_STR(s) {(const uint8_t *)(s), sizeof(s) - 1}

/* ------------------------------------------------------------------------------------------ */
/* Errors */

static SbStatus fail(SbError *err, uint32_t kind, double value, const char *fmt, ...) {
    if (err != NULL) {
        char buf[512];
        va_list ap;
        va_start(ap, fmt);
        int written = vsnprintf(buf, sizeof buf, fmt, ap);
        va_end(ap);
        size_t n = written < 0 ? 0 : (size_t)written;
        if (n >= sizeof buf) n = sizeof buf - 1;
        if (n > err->capacity) n = err->capacity; /* ASCII: any cut is a character boundary */
        if (err->message != NULL) {
            memcpy(err->message, buf, n);
            err->len = n;
        } else {
            err->len = 0;
        }
        err->kind = kind;
        err->value = value;
    }
    return SB_ERROR;
}

/* ------------------------------------------------------------------------------------------ */
/* Minimal JSON reading (enough for the compact JSON serde_json writes) */

static const char *skip_ws(const char *p) {
    while (*p == ' ' || *p == '\n' || *p == '\r' || *p == '\t') p++;
    return p;
}

/* The value after `"key":` at or after `from`, or NULL. Inside JSON strings every quote is
 * escaped, so a match is always a key. */
static const char *find_key(const char *from, const char *key) {
    char pattern[64];
    snprintf(pattern, sizeof pattern, "\"%s\"", key);
    for (const char *p = strstr(from, pattern); p != NULL; p = strstr(p + 1, pattern)) {
        const char *q = skip_ws(p + strlen(pattern));
        if (*q == ':') return skip_ws(q + 1);
    }
    return NULL;
}

/* A number; `null` (serde_json's infinity) reads as `if_null`. */
static double read_number(const char *p, double if_null, int *ok) {
    if (p == NULL) {
        *ok = 0;
        return 0.0;
    }
    if (strncmp(p, "null", 4) == 0) return if_null;
    char *end = NULL;
    double x = strtod(p, &end);
    if (end == p) *ok = 0;
    return x;
}

/* The numbers of the array at `p` (nested arrays flattened): stores up to `max` into `out` and
 * returns how many there are, or -1 if `p` is not an array of numbers. */
static long read_numbers(const char *p, double *out, size_t max) {
    if (p == NULL || *p != '[') return -1;
    long count = 0;
    int depth = 0;
    while (*p != '\0') {
        if (*p == '[') {
            depth++;
            p++;
        } else if (*p == ']') {
            p++;
            if (--depth == 0) return count;
        } else if (*p == ',' || *p == ' ' || *p == '\n' || *p == '\r' || *p == '\t') {
            p++;
        } else {
            char *end = NULL;
            double x = strtod(p, &end);
            if (end == p) return -1;
            if ((size_t)count < max) out[count] = x;
            count++;
            p = end;
        }
    }
    return -1;
}

/* ------------------------------------------------------------------------------------------ */
/* The world */

typedef struct World {
    size_t n;
    double dt, time, diverge_at;
    int has_diverge_at, pd;
    /* n values each, in one allocation */
    double *q, *v, *tau, *kp, *kd, *limit, *sp, *sd, *target, *ff, *cmd;
} World;

static World *world_new(size_t n) {
    World *w = calloc(1, sizeof *w);
    double *block = calloc(11 * (n ? n : 1), sizeof(double));
    if (w == NULL || block == NULL) {
        free(w);
        free(block);
        return NULL;
    }
    w->n = n;
    double **arrays[] = {&w->q,  &w->v,  &w->tau,    &w->kp, &w->kd, &w->limit,
                         &w->sp, &w->sd, &w->target, &w->ff, &w->cmd};
    for (size_t i = 0; i < 11; i++) *arrays[i] = block + i * n;
    for (size_t i = 0; i < n; i++) w->sp[i] = w->sd[i] = 1.0;
    return w;
}

static void world_destroy(void *ctx) {
    World *w = ctx;
    if (w == NULL) return;
    free(w->q); /* the block */
    free(w);
}

static SbStatus world_dims(void *ctx, SbWorldDims *out) {
    const World *w = ctx;
    out->nq = w->n;
    out->nv = w->n;
    out->dof = w->n;
    out->contacts = 0;
    out->links = w->n + 1;
    return SB_OK;
}

static SbStatus check_values(const char *what, const double *x, size_t n, size_t expected,
                             SbError *err) {
    if (n != expected)
        return fail(err, SB_ERR_INVALID_INPUT, 0.0, "%s: has %zu values, the world needs %zu",
                    what, n, expected);
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return fail(err, SB_ERR_INVALID_INPUT, 0.0, "%s: value %zu is not finite", what, i);
    return SB_OK;
}

static void go_limp(World *w) {
    w->pd = 0;
    for (size_t i = 0; i < w->n; i++) w->cmd[i] = 0.0;
}

static SbStatus world_reset(void *ctx, const double *q, size_t nq, const double *v, size_t nv,
                            SbError *err) {
    World *w = ctx;
    if (check_values("reset q", q, nq, w->n, err) != SB_OK) return SB_ERROR;
    if (check_values("reset v", v, nv, w->n, err) != SB_OK) return SB_ERROR;
    for (size_t i = 0; i < w->n; i++) {
        w->q[i] = q[i];
        w->v[i] = v[i];
        w->tau[i] = 0.0;
    }
    w->time = 0.0;
    go_limp(w);
    return SB_OK;
}

static SbStatus world_command_pd(void *ctx, const double *targets, const double *feedforward,
                                 size_t n, SbError *err) {
    World *w = ctx;
    if (check_values("pd targets", targets, n, w->n, err) != SB_OK) return SB_ERROR;
    if (feedforward != NULL &&
        check_values("feed-forward torques", feedforward, n, w->n, err) != SB_OK)
        return SB_ERROR;
    for (size_t i = 0; i < n; i++) {
        w->target[i] = targets[i];
        w->ff[i] = feedforward != NULL ? feedforward[i] : 0.0;
    }
    w->pd = 1;
    return SB_OK;
}

static SbStatus world_command_torque(void *ctx, const double *tau, size_t n, SbError *err) {
    World *w = ctx;
    if (check_values("torques", tau, n, w->n, err) != SB_OK) return SB_ERROR;
    for (size_t i = 0; i < n; i++) w->cmd[i] = tau[i];
    w->pd = 0;
    return SB_OK;
}

static SbStatus world_step(void *ctx, SbError *err) {
    World *w = ctx;
    if (w->has_diverge_at && w->time + w->dt > w->diverge_at)
        return fail(err, SB_ERR_DIVERGED, w->time,
                    "the C joints blew up (diverge_at = %g s reached)", w->diverge_at);
    const double dt = w->dt;
    for (size_t i = 0; i < w->n; i++) {
        double raw = w->pd ? w->sp[i] * w->kp[i] * (w->target[i] - w->q[i]) -
                                 w->sd[i] * w->kd[i] * w->v[i] + w->ff[i]
                           : w->cmd[i];
        double tau = raw < -w->limit[i] ? -w->limit[i] : raw > w->limit[i] ? w->limit[i] : raw;
        w->q[i] += w->v[i] * dt + 0.5 * tau * dt * dt;
        w->v[i] += tau * dt;
        w->tau[i] = tau;
        if (!isfinite(w->q[i]) || !isfinite(w->v[i]))
            return fail(err, SB_ERR_DIVERGED, w->time, "joint %zu is not finite", i);
    }
    w->time += dt;
    return SB_OK;
}

static SbStatus world_read_state(void *ctx, SbStateBuffers *out, SbError *err) {
    const World *w = ctx;
    if (out == NULL) return fail(err, SB_ERR_INVALID_INPUT, 0.0, "state: null buffers");
    out->time = w->time;
    for (size_t i = 0; i < w->n; i++) {
        out->q[i] = w->q[i];
        out->v[i] = w->v[i];
        out->tau[i] = w->tau[i];
    }
    for (int k = 0; k < 3; k++) {
        out->base_position[k] = 0.0;
        out->base_linear_velocity[k] = 0.0;
        out->base_angular_velocity[k] = 0.0;
        out->imu_angular_velocity[k] = 0.0;
        out->imu_linear_acceleration[k] = 0.0;
        out->imu_projected_gravity[k] = k == 2 ? -1.0 : 0.0;
    }
    out->imu_linear_acceleration[2] = 9.81;
    for (int k = 0; k < 4; k++) out->base_orientation_xyzw[k] = k == 3 ? 1.0 : 0.0;
    return SB_OK;
}

static SbStatus world_push(void *ctx, const double (*delta)[3], SbError *err) {
    (void)ctx;
    (void)delta;
    return fail(err, SB_ERR_UNSUPPORTED, 0.0, "push: the C joints are bolted to the world");
}

static SbStatus world_set_dynamics(void *ctx, SbStr params_json, SbError *err) {
    World *w = ctx;
    char *json = malloc(params_json.len + 1);
    if (json == NULL) return fail(err, SB_ERR_FAILED, 0.0, "out of memory");
    memcpy(json, params_json.ptr, params_json.len);
    json[params_json.len] = '\0';
    double *scale = malloc(2 * (w->n ? w->n : 1) * sizeof(double));
    long count = scale ? read_numbers(find_key(json, "gain_scale"), scale, 2 * w->n) : -1;
    free(json);
    if (count != (long)(2 * w->n)) {
        free(scale);
        return fail(err, SB_ERR_INVALID_INPUT, 0.0,
                    "dynamics parameters: gain_scale has %ld numbers, the world needs %zu pairs",
                    count, w->n);
    }
    for (size_t i = 0; i < w->n; i++) {
        w->sp[i] = scale[2 * i];
        w->sd[i] = scale[2 * i + 1];
    }
    free(scale);
    return SB_OK;
}

#ifndef SBT_OLD_WORLD_TABLE
static SbStatus world_link_poses(void *ctx, SbPose *out, size_t n, SbError *err) {
    const World *w = ctx;
    if (n != w->n + 1)
        return fail(err, SB_ERR_INVALID_INPUT, 0.0, "link poses: %zu given, the world has %zu",
                    n, w->n + 1);
    for (size_t l = 0; l < n; l++) {
        double angle = l == 0 ? 0.0 : w->q[l - 1];
        out[l].position[0] = (double)l;
        out[l].position[1] = 0.0;
        out[l].position[2] = 0.0;
        out[l].orientation_xyzw[0] = 0.0;
        out[l].orientation_xyzw[1] = 0.0;
        out[l].orientation_xyzw[2] = sin(0.5 * angle);
        out[l].orientation_xyzw[3] = cos(0.5 * angle);
    }
    return SB_OK;
}
#endif

static const SbWorldVTable WORLD_VTABLE = {
#ifdef SBT_OLD_WORLD_TABLE
    /* An older ABI minor's table: everything before `link_poses`. */
    .struct_size = offsetof(SbWorldVTable, link_poses),
#else
    .struct_size = sizeof(SbWorldVTable),
#endif
    .destroy = world_destroy,
    .dims = world_dims,
    .reset = world_reset,
    .command_pd = world_command_pd,
    .command_torque = world_command_torque,
    .step = world_step,
    .read_state = world_read_state,
    .push = world_push,
    .set_dynamics = world_set_dynamics,
#ifdef SBT_OLD_WORLD_TABLE
    .link_poses = NULL, /* past struct_size: the host must never read it */
#else
    .link_poses = world_link_poses,
#endif
};

/* ------------------------------------------------------------------------------------------ */
/* The backend */

static SbStatus parse_spec(const char *json, World **out, SbError *err) {
    int ok = 1;
    double dt = read_number(find_key(json, "dt"), 0.0, &ok);
    if (!ok || !(dt > 0.0))
        return fail(err, SB_ERR_INVALID_SPEC, 0.0, "dt must be a positive number");
    const char *floating = find_key(json, "floating_base");
    if (floating != NULL && strncmp(floating, "true", 4) == 0)
        return fail(err, SB_ERR_INVALID_SPEC, 0.0,
                    "the C joints need a fixed base (floating_base = false)");

    const char *actuators = find_key(json, "actuators");
    if (actuators == NULL || *actuators != '[')
        return fail(err, SB_ERR_INVALID_SPEC, 0.0, "no actuators array");
    const char *end = strchr(actuators, ']'); /* actuator objects hold no arrays */
    size_t n = 0;
    for (const char *p = strstr(actuators, "\"kp\""); p != NULL && p < end;
         p = strstr(p + 1, "\"kp\""))
        n++;

    World *w = world_new(n);
    if (w == NULL) return fail(err, SB_ERR_FAILED, 0.0, "out of memory");
    w->dt = dt;
    const char *object = actuators;
    for (size_t i = 0; i < n; i++) {
        object = strchr(object + 1, '{');
        w->kp[i] = read_number(find_key(object, "kp"), 0.0, &ok);
        w->kd[i] = read_number(find_key(object, "kd"), 0.0, &ok);
        w->limit[i] = read_number(find_key(object, "torque_limit"), HUGE_VAL, &ok);
    }
    long nq = read_numbers(find_key(json, "initial_q"), w->q, n);
    long nv = read_numbers(find_key(json, "initial_v"), w->v, n);
    if (!ok || nq != (long)n || nv != (long)n) {
        world_destroy(w);
        return fail(err, SB_ERR_INVALID_SPEC, 0.0,
                    "%zu actuators, but initial_q has %ld values and initial_v %ld", n, nq, nv);
    }
    const char *options = find_key(json, "options");
    const char *diverge_at = options != NULL ? find_key(options, "diverge_at") : NULL;
    if (diverge_at != NULL) {
        w->diverge_at = read_number(diverge_at, 0.0, &ok);
        w->has_diverge_at = 1;
    }
    *out = w;
    return SB_OK;
}

static SbStatus create_world(SbStr spec_json, SbWorldHandle *out, SbError *err) {
    char *json = malloc(spec_json.len + 1);
    if (json == NULL) return fail(err, SB_ERR_FAILED, 0.0, "out of memory");
    memcpy(json, spec_json.ptr, spec_json.len);
    json[spec_json.len] = '\0';
    World *w = NULL;
    SbStatus status = parse_spec(json, &w, err);
    free(json);
    if (status != SB_OK) return status;
    out->ctx = w;
    out->vtable = &WORLD_VTABLE;
    return SB_OK;
}

static const SbBackendVTable BACKEND_VTABLE = {
    .struct_size = sizeof(SbBackendVTable),
    .create_world = create_world,
};

static const SbDescriptor DESCRIPTOR = {
    .magic = SBT_MAGIC,
    .abi_major = SBT_ABI_MAJOR,
    .abi_minor = SB_ABI_MINOR,
    .struct_size = sizeof(SbDescriptor),
    .kind = SB_KIND_BACKEND,
    .name = SBT_STR(SBT_NAME),
    .version = SBT_STR("1.2.3"),
    .sdk_version = SBT_STR("C header"),
    .vtable = &BACKEND_VTABLE,
};

SIGNBOT_PLUGIN_EXPORT const SbDescriptor *signbot_plugin_entry(void) {
    return &DESCRIPTOR;
}
