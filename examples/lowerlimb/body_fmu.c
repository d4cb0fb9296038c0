/* StanceBody.fmu: the body over the stance leg, as a native FMI 2.0 co-simulation FMU.
 *
 * A point mass at the hip on a massless, compliant stance leg that runs from the hip
 * to the ankle of the prosthetic foot (the spring-mass walking model): the leg pushes
 * along the hip-ankle line with F = k (L0 - L) while compressed (L < L0), never pulls.
 *
 *   m x_hip'' = F u,  m y_hip'' = F u_y - m g,  u = (hip - ankle) / L
 *
 * Inputs: the ankle position (from the foot FMU). Outputs: the load the leg puts on the
 * pylon (vertical_load = F u_y, positive down; horizontal_load = F u_x, positive back,
 * the foot FMU's convention), the shank's angle from vertical (pylon_angle, positive
 * = hip behind the ankle, as at heel strike), the hip position, leg force and length.
 * The load and angle depend directly on the ankle input; the hip on the state only.
 *
 * Parameters (start values): body_mass 80 kg, height 1.75 m; hip mass = body mass less
 * the stance shank and foot (0.0465 + 0.0145 of body mass) and leg rest length L0 =
 * hip (greater trochanter, 0.530 H) to ankle (0.039 H) height, from Winter, Biomechanics
 * and Motor Control of Human Movement, 4th ed. (2009), Table 4.1 and Fig. 4.1;
 * leg_stiffness 20 kN/m, the compliant walking leg of Geyer, Seyfarth and Blickhan,
 * Proc. R. Soc. B 273 (2006) 2861-2867; attack_angle, speed_x, speed_y: the leg angle
 * from vertical and the hip velocity at heel strike, where the leg is at rest length.
 * The hip is integrated with the ankle held over each communication step (semi-implicit
 * Euler, substeps of at most 0.1 ms).
 *
 * Built by examples/lowerlimb/lowerlimb.py with -DBODY_GUID="...".
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime, fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(void *, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

#define EXPORT __attribute__((visibility("default")))
#define GRAVITY 9.81
#define SHANK_FOOT_MASS_FRACTION (0.0465 + 0.0145) /* Winter (2009) Table 4.1: leg, foot */
#define LEG_LENGTH_FRACTION (0.530 - 0.039)      /* Winter (2009) Fig. 4.1: trochanter, ankle */
#define MAX_SUBSTEP 1e-4

enum { ANKLE_X = 1, ANKLE_Y, VERTICAL_LOAD, HORIZONTAL_LOAD, PYLON_ANGLE, HIP_X, HIP_Y, LEG_FORCE, LEG_LENGTH,
       BODY_MASS, HEIGHT, LEG_STIFFNESS, ATTACK_ANGLE, SPEED_X, SPEED_Y, N_VARIABLES };
enum { INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED };

typedef struct {
    char name[256];
    fmi2CallbackLogger logger;
    void *environment;
    int phase;
    double v[N_VARIABLES]; /* by value reference: inputs, parameters, and outputs computed on demand */
    double hip[2], velocity[2], time;
} Body;

static void say(Body *b, fmi2Status status, const char *format, ...) {
    char message[1024];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    if (b->logger) b->logger(b->environment, b->name, status, status == fmi2OK ? "logAll" : "logStatusError",
                             "%s", message);
    else fprintf(stderr, "StanceBody %s: %s\n", b->name, message);
}

static double hip_mass(const Body *b) { return b->v[BODY_MASS] * (1.0 - SHANK_FOOT_MASS_FRACTION); }
static double rest_length(const Body *b) { return b->v[HEIGHT] * LEG_LENGTH_FRACTION; }

/* Leg force F (>= 0) and unit vector u from ankle to hip, for the hip at p. */
static double leg(const Body *b, const double p[2], double u[2], double *length) {
    double dx = p[0] - b->v[ANKLE_X], dy = p[1] - b->v[ANKLE_Y];
    double L = sqrt(dx * dx + dy * dy);
    u[0] = dx / L;
    u[1] = dy / L;
    *length = L;
    double compression = rest_length(b) - L;
    return compression > 0.0 ? b->v[LEG_STIFFNESS] * compression : 0.0;
}

static void update_outputs(Body *b) {
    double u[2], L;
    double F = leg(b, b->hip, u, &L);
    b->v[VERTICAL_LOAD] = F * u[1];
    b->v[HORIZONTAL_LOAD] = F * u[0];
    b->v[PYLON_ANGLE] = atan2(-u[0], u[1]);
    b->v[HIP_X] = b->hip[0];
    b->v[HIP_Y] = b->hip[1];
    b->v[LEG_FORCE] = F;
    b->v[LEG_LENGTH] = L;
}

static void start_values(Body *b) {
    memset(b->v, 0, sizeof b->v);
    b->v[BODY_MASS] = 80.0;
    b->v[HEIGHT] = 1.75;
    b->v[LEG_STIFFNESS] = 20e3;
    b->v[ATTACK_ANGLE] = 0.26;
    b->v[SPEED_X] = 1.2;
    b->v[SPEED_Y] = -0.1;
    b->v[ANKLE_Y] = 0.1;
    b->hip[0] = b->hip[1] = b->velocity[0] = b->velocity[1] = b->time = 0.0;
    b->phase = INSTANTIATED;
}

/* at heel strike: the leg at rest length at attack_angle from vertical, hip behind the ankle */
static void place_hip(Body *b) {
    double L0 = rest_length(b), a = b->v[ATTACK_ANGLE];
    b->hip[0] = b->v[ANKLE_X] - L0 * sin(a);
    b->hip[1] = b->v[ANKLE_Y] + L0 * cos(a);
    b->velocity[0] = b->v[SPEED_X];
    b->velocity[1] = b->v[SPEED_Y];
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                     const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                     fmi2Boolean loggingOn) {
    (void)resources; (void)visible; (void)loggingOn;
    Body *b = calloc(1, sizeof *b);
    if (!b) return NULL;
    snprintf(b->name, sizeof b->name, "%s", name ? name : "StanceBody");
    b->logger = functions ? functions->logger : NULL;
    b->environment = functions ? functions->componentEnvironment : NULL;
    if (type != fmi2CoSimulation || !guid || strcmp(guid, BODY_GUID) != 0) {
        say(b, fmi2Error, "fmi2Instantiate: StanceBody is a co-simulation FMU with GUID %s", BODY_GUID);
        free(b);
        return NULL;
    }
    start_values(b);
    return b;
}

EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)c; (void)on; (void)n; (void)cat;
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real start,
                                      fmi2Boolean sd, fmi2Real stop) {
    (void)td; (void)tol; (void)sd; (void)stop;
    ((Body *)c)->time = start;
    return fmi2OK;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    ((Body *)c)->phase = INITIALIZATION;
    return fmi2OK;
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Body *b = c;
    if (!(b->v[BODY_MASS] > 0 && b->v[HEIGHT] > 0 && b->v[LEG_STIFFNESS] > 0)) {
        say(b, fmi2Error, "fmi2ExitInitializationMode: body_mass, height and leg_stiffness must be > 0");
        return fmi2Error;
    }
    place_hip(b);
    b->phase = STEPPING;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    ((Body *)c)->phase = TERMINATED;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    start_values(c);
    return fmi2OK;
}

static int known(Body *b, const char *call, fmi2ValueReference vr) {
    if (vr >= 1 && vr < N_VARIABLES) return 1;
    say(b, fmi2Error, "%s: unknown value reference %u", call, vr);
    return 0;
}

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Body *b = c;
    if (b->phase == INSTANTIATED || b->phase == INITIALIZATION) {
        place_hip(b); /* what exitInitializationMode will do, for the initial outputs */
    }
    update_outputs(b);
    for (size_t i = 0; i < n; i++) {
        if (!known(b, "fmi2GetReal", vr[i])) return fmi2Error;
        value[i] = b->v[vr[i]];
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Body *b = c;
    for (size_t i = 0; i < n; i++) {
        if (!known(b, "fmi2SetReal", vr[i])) return fmi2Error;
        if (vr[i] >= VERTICAL_LOAD && vr[i] <= LEG_LENGTH) {
            say(b, fmi2Error, "fmi2SetReal: value reference %u is an output", vr[i]);
            return fmi2Error;
        }
        if (vr[i] >= BODY_MASS && b->phase >= STEPPING) {
            say(b, fmi2Error, "fmi2SetReal: parameter %u is fixed after initialisation", vr[i]);
            return fmi2Error;
        }
        if (!isfinite(value[i])) {
            say(b, fmi2Error, "fmi2SetReal: value reference %u = %g: expected a finite number", vr[i], value[i]);
            return fmi2Error;
        }
    }
    for (size_t i = 0; i < n; i++) b->v[vr[i]] = value[i];
    return fmi2OK;
}

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    (void)noSetPrior;
    Body *b = c;
    if (b->phase != STEPPING || !(h > 0)) {
        say(b, fmi2Error, "fmi2DoStep: not initialised, or step size %g <= 0", h);
        return fmi2Error;
    }
    if (fabs(t - b->time) > 1e-9 * fmax(1.0, fabs(t))) {
        say(b, fmi2Error, "fmi2DoStep: at t = %.9g s, not %.9g s", b->time, t);
        return fmi2Error;
    }
    int n = (int)ceil(h / MAX_SUBSTEP - 1e-9);
    double dt = h / n, m = hip_mass(b);
    for (int k = 0; k < n; k++) {
        double u[2], L;
        double F = leg(b, b->hip, u, &L);
        b->velocity[0] += dt * F * u[0] / m;
        b->velocity[1] += dt * (F * u[1] / m - GRAVITY);
        b->hip[0] += dt * b->velocity[0];
        b->hip[1] += dt * b->velocity[1];
    }
    b->time = t + h;
    return fmi2OK;
}

#define UNSUPPORTED(call)                                                     \
    do {                                                                      \
        say((Body *)c, fmi2Error, "%s: not supported by StanceBody", call);   \
        return fmi2Error;                                                     \
    } while (0)

EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    (void)vr; (void)v; if (n) UNSUPPORTED("fmi2GetInteger"); return fmi2OK; }
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    (void)vr; (void)v; if (n) UNSUPPORTED("fmi2SetInteger"); return fmi2OK; }
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)vr; (void)v; if (n) UNSUPPORTED("fmi2GetBoolean"); return fmi2OK; }
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)vr; (void)v; if (n) UNSUPPORTED("fmi2SetBoolean"); return fmi2OK; }
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)vr; (void)v; if (n) UNSUPPORTED("fmi2GetString"); return fmi2OK; }
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)vr; (void)v; if (n) UNSUPPORTED("fmi2SetString"); return fmi2OK; }
EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; UNSUPPORTED("fmi2GetFMUstate"); }
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; UNSUPPORTED("fmi2SetFMUstate"); }
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; UNSUPPORTED("fmi2FreeFMUstate"); }
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)s; (void)n; UNSUPPORTED("fmi2SerializedFMUstateSize"); }
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)s; (void)b; (void)n; UNSUPPORTED("fmi2SerializeFMUstate"); }
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) {
    (void)s; (void)b; (void)n; UNSUPPORTED("fmi2DeSerializeFMUstate"); }
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference a[], size_t na,
                                               const fmi2ValueReference k[], size_t nk, const fmi2Real d[],
                                               fmi2Real e[]) {
    (void)a; (void)na; (void)k; (void)nk; (void)d; (void)e; UNSUPPORTED("fmi2GetDirectionalDerivative"); }
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                              const fmi2Integer o[], const fmi2Real v[]) {
    (void)vr; (void)n; (void)o; (void)v; UNSUPPORTED("fmi2SetRealInputDerivatives"); }
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                               const fmi2Integer o[], fmi2Real v[]) {
    (void)vr; (void)n; (void)o; (void)v; UNSUPPORTED("fmi2GetRealOutputDerivatives"); }
EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { UNSUPPORTED("fmi2CancelStep"); }
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) {
    (void)s; (void)v; UNSUPPORTED("fmi2GetStatus"); }
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (s == fmi2LastSuccessfulTime && v) { *v = ((Body *)c)->time; return fmi2OK; }
    UNSUPPORTED("fmi2GetRealStatus"); }
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) {
    (void)s; (void)v; UNSUPPORTED("fmi2GetIntegerStatus"); }
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    if (s == fmi2Terminated && v) { *v = 0; return fmi2OK; }
    UNSUPPORTED("fmi2GetBooleanStatus"); }
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) {
    (void)s; (void)v; UNSUPPORTED("fmi2GetStringStatus"); }
