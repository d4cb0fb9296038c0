/* Co-simulation master in C for examples/lowerlimb: FootProsthesis.fmu coupled to
 * StanceBody.fmu, the same fixed-step loop as lowerlimb.py runs with FMPy.
 *
 *   cosim_master FOOT_DIR FOOT_GUID BODY_DIR BODY_GUID DURATION STEP [HYSTERESIS SOLE_LAYER] > run.csv
 *
 * HYSTERESIS and SOLE_LAYER, when given, set the foot's parameters of those names
 * (the laminate's loss fraction and the sole layer: none, shoe or mounts) before it is
 * initialised; without them the foot keeps its start values.
 * FOOT_DIR and BODY_DIR are the unpacked FMUs. At every communication point t: read the
 * foot's ankle position, give it to the body, read the body's load on the pylon and
 * shank angle (they depend directly on the ankle), give those to the foot, then step
 * both from t to t + STEP. The run stops at DURATION, or at take-off: the first point
 * where the leg force is zero after it exceeded 10 % of body weight. One CSV row per
 * point on stdout; messages and errors on stderr; exit code 0 when the run completed.
 * The value references are those of the two modelDescription.xml files (lowerlimb.py
 * checks them before it runs this master).
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *Component;
typedef unsigned int VR;
typedef void (*Logger)(void *, const char *, int, const char *, const char *, ...);
typedef struct {
    Logger logger;
    void *(*allocate)(size_t, size_t);
    void (*release)(void *);
    void (*step_finished)(void *, int);
    void *environment;
} Callbacks;

typedef struct {
    void *library;
    Component c;
    Component (*instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int);
    void (*free_instance)(Component);
    int (*setup)(Component, int, double, double, int, double);
    int (*enter)(Component);
    int (*exit_init)(Component);
    int (*terminate)(Component);
    int (*get_real)(Component, const VR *, size_t, double *);
    int (*set_real)(Component, const VR *, size_t, const double *);
    int (*set_string)(Component, const VR *, size_t, const char *const *);
    int (*get_bool)(Component, const VR *, size_t, int *);
    int (*do_step)(Component, double, double, int);
} Unit;

/* FootProsthesis.fmu */
enum { F_PYLON_ANGLE = 1, F_VERTICAL_LOAD, F_HORIZONTAL_LOAD, F_GRF_VERTICAL, F_GRF_HORIZONTAL, F_COP_X,
       F_ANKLE_X = 11, F_ANKLE_Y = 12, F_IN_CONTACT = 13, F_SOLE_LAYER = 19, F_HYSTERESIS = 21 };
/* StanceBody.fmu */
enum { B_ANKLE_X = 1, B_ANKLE_Y, B_VERTICAL_LOAD, B_HORIZONTAL_LOAD, B_PYLON_ANGLE, B_HIP_X, B_HIP_Y, B_LEG_FORCE,
       B_BODY_MASS = 10 };

static void logger(void *env, const char *name, int status, const char *category, const char *format, ...) {
    (void)env; (void)category;
    if (status == 0) return;
    va_list args;
    va_start(args, format);
    fprintf(stderr, "[%s status %d] ", name, status);
    vfprintf(stderr, format, args);
    fprintf(stderr, "\n");
    va_end(args);
}

static void *need(void *library, const char *name) {
    void *f = dlsym(library, name);
    if (!f) {
        fprintf(stderr, "cosim_master: %s missing\n", name);
        exit(2);
    }
    return f;
}

static int load(Unit *u, const char *dir, const char *model, const char *guid, const Callbacks *callbacks) {
    char path[4096], uri[4200];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, model);
    u->library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!u->library) {
        fprintf(stderr, "cosim_master: cannot load %s: %s\n", path, dlerror());
        return 0;
    }
    u->instantiate = need(u->library, "fmi2Instantiate");
    u->free_instance = need(u->library, "fmi2FreeInstance");
    u->setup = need(u->library, "fmi2SetupExperiment");
    u->enter = need(u->library, "fmi2EnterInitializationMode");
    u->exit_init = need(u->library, "fmi2ExitInitializationMode");
    u->terminate = need(u->library, "fmi2Terminate");
    u->get_real = need(u->library, "fmi2GetReal");
    u->set_real = need(u->library, "fmi2SetReal");
    u->set_string = need(u->library, "fmi2SetString");
    u->get_bool = need(u->library, "fmi2GetBoolean");
    u->do_step = need(u->library, "fmi2DoStep");
    snprintf(uri, sizeof uri, "file://%s/resources", dir); /* an absolute dir gives file:///... */
    u->c = u->instantiate(model, 1, guid, uri, callbacks, 0, 0);
    return u->c != NULL;
}

#define CHECK(call)                                                          \
    do {                                                                     \
        int status_ = (call);                                                \
        if (status_ > 1) {                                                   \
            fprintf(stderr, "cosim_master: %s returned %d\n", #call, status_); \
            ok = 0;                                                          \
            goto done;                                                       \
        }                                                                    \
    } while (0)

int main(int argc, char **argv) {
    if ((argc != 7 && argc != 9) || argv[1][0] != '/' || argv[3][0] != '/') {
        fprintf(stderr, "usage: cosim_master FOOT_DIR FOOT_GUID BODY_DIR BODY_GUID DURATION STEP "
                        "[HYSTERESIS SOLE_LAYER] (absolute folders)\n");
        return 2;
    }
    double duration = strtod(argv[5], NULL), h = strtod(argv[6], NULL);
    Callbacks callbacks = {logger, calloc, free, NULL, NULL};
    Unit foot = {0}, body = {0};
    int ok = load(&foot, argv[1], "FootProsthesis", argv[2], &callbacks) &&
             load(&body, argv[3], "StanceBody", argv[4], &callbacks);
    if (!ok) goto done;

    VR f_in[] = {F_PYLON_ANGLE, F_VERTICAL_LOAD, F_HORIZONTAL_LOAD};
    VR f_out[] = {F_GRF_VERTICAL, F_GRF_HORIZONTAL, F_COP_X, F_ANKLE_X, F_ANKLE_Y};
    VR b_in[] = {B_ANKLE_X, B_ANKLE_Y};
    VR b_out[] = {B_VERTICAL_LOAD, B_HORIZONTAL_LOAD, B_PYLON_ANGLE, B_HIP_X, B_HIP_Y, B_LEG_FORCE};
    VR contact = F_IN_CONTACT, mass = B_BODY_MASS;
    double fo[5], bo[6], fi[3], bi[2], body_mass = 0.0;
    int in_contact = 0;

    CHECK(foot.setup(foot.c, 0, 0.0, 0.0, 0, 0.0));
    CHECK(body.setup(body.c, 0, 0.0, 0.0, 0, 0.0));
    CHECK(foot.enter(foot.c));
    CHECK(body.enter(body.c));
    if (argc == 9) { /* the foot's laminate loss and sole layer */
        VR hysteresis = F_HYSTERESIS, sole = F_SOLE_LAYER;
        double loss = strtod(argv[7], NULL);
        const char *layer = argv[8];
        CHECK(foot.set_real(foot.c, &hysteresis, 1, &loss));
        CHECK(foot.set_string(foot.c, &sole, 1, &layer));
    }
    CHECK(body.get_real(body.c, b_out, 6, bo)); /* the shank angle at heel strike places the foot */
    CHECK(body.get_real(body.c, &mass, 1, &body_mass));
    fi[0] = bo[2];
    fi[1] = fi[2] = 0.0;
    CHECK(foot.set_real(foot.c, f_in, 3, fi));
    CHECK(foot.exit_init(foot.c));
    CHECK(foot.get_real(foot.c, f_out, 5, fo));
    bi[0] = fo[3];
    bi[1] = fo[4];
    CHECK(body.set_real(body.c, b_in, 2, bi));
    CHECK(body.exit_init(body.c));

    printf("time_s,grf_vertical_N,grf_horizontal_N,cop_x_m,ankle_x_m,ankle_y_m,in_contact,vertical_load_N,"
           "horizontal_load_N,pylon_angle_rad,hip_x_m,hip_y_m,leg_force_N\n");
    int loaded = 0;
    for (long k = 0;; k++) {
        double t = k * h;
        CHECK(foot.get_real(foot.c, f_out, 5, fo));
        CHECK(foot.get_bool(foot.c, &contact, 1, &in_contact));
        bi[0] = fo[3];
        bi[1] = fo[4];
        CHECK(body.set_real(body.c, b_in, 2, bi));
        CHECK(body.get_real(body.c, b_out, 6, bo));
        printf("%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", t, fo[0], fo[1],
               fo[2], fo[3], fo[4], in_contact, bo[0], bo[1], bo[2], bo[3], bo[4], bo[5]);
        if (bo[5] > 0.1 * 9.81 * body_mass) loaded = 1;
        if ((loaded && bo[5] == 0.0) || t + 0.5 * h > duration) break;
        fi[0] = bo[2];
        fi[1] = bo[0];
        fi[2] = bo[1];
        CHECK(foot.set_real(foot.c, f_in, 3, fi));
        CHECK(foot.do_step(foot.c, t, h, 1));
        CHECK(body.do_step(body.c, t, h, 1));
    }
    CHECK(foot.terminate(foot.c));
    CHECK(body.terminate(body.c));
done:
    if (foot.c) foot.free_instance(foot.c);
    if (body.c) body.free_instance(body.c);
    if (foot.library) dlclose(foot.library);
    if (body.library) dlclose(body.library);
    return ok ? 0 : 1;
}
