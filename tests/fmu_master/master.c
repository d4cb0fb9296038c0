/* A small FMI 2.0 co-simulation master for the tests: loads an FMU's shared library and
 * runs a script of FMI calls read from stdin, one call per line, printing each call's
 * status (and values) on stdout:
 *
 *   inst NAME URI LOGGING      fmi2Instantiate (becomes the current instance)
 *   use K                      make instance K (0, 1, ... in creation order) current
 *   setup START | enter | exit | term | reset | free
 *   setr N VR... VALUE...      fmi2SetReal          getr N VR...    fmi2GetReal
 *   seti / geti, setb / getb   the same for Integer and Boolean
 *   sets VR TEXT               fmi2SetString (TEXT to the end of the line)   gets VR
 *   step T H                   fmi2DoStep
 *   save K | restore K | freestate K            fmi2Get/Set/FreeFMUstate with slot K
 *   serialize K FILE | deserialize FILE K       fmi2Serialize/DeSerializeFMUstate
 *   lasttime | terminated      fmi2GetRealStatus / fmi2GetBooleanStatus
 *   time N H T                 N doSteps of H from T, inputs as they are; prints the median
 *                              and total wall time of one doStep [s]
 *
 * Output lines: "CALL STATUS [values]" with STATUS the fmi2Status number; logger
 * messages as "log STATUS CATEGORY MESSAGE". The exit code is 0 when the script
 * ran to its end, whatever the statuses.
 *
 *   master LIBRARY GUID < script
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef void *Component;
typedef unsigned int VR;
typedef int Status;
typedef void (*Logger)(void *, const char *, Status, const char *, const char *, ...);
typedef struct {
    Logger logger;
    void *(*allocate)(size_t, size_t);
    void (*release)(void *);
    void (*step_finished)(void *, Status);
    void *environment;
} Callbacks;

static struct {
    Component (*instantiate)(const char *, int, const char *, const char *, const Callbacks *, int, int);
    void (*free_instance)(Component);
    Status (*setup)(Component, int, double, double, int, double);
    Status (*enter)(Component);
    Status (*exit_init)(Component);
    Status (*terminate)(Component);
    Status (*reset)(Component);
    Status (*get_real)(Component, const VR *, size_t, double *);
    Status (*set_real)(Component, const VR *, size_t, const double *);
    Status (*get_int)(Component, const VR *, size_t, int *);
    Status (*set_int)(Component, const VR *, size_t, const int *);
    Status (*get_bool)(Component, const VR *, size_t, int *);
    Status (*set_bool)(Component, const VR *, size_t, const int *);
    Status (*get_string)(Component, const VR *, size_t, const char **);
    Status (*set_string)(Component, const VR *, size_t, const char **);
    Status (*do_step)(Component, double, double, int);
    Status (*get_state)(Component, void **);
    Status (*set_state)(Component, void *);
    Status (*free_state)(Component, void **);
    Status (*state_size)(Component, void *, size_t *);
    Status (*serialize)(Component, void *, char *, size_t);
    Status (*deserialize)(Component, const char *, size_t, void **);
    Status (*real_status)(Component, int, double *);
    Status (*bool_status)(Component, int, int *);
} F;

static void logger(void *env, const char *name, Status status, const char *category, const char *format, ...) {
    (void)env; (void)name;
    char message[8192];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    for (char *p = message; *p; p++)
        if (*p == '\n') *p = ' ';
    printf("log %d %s %s\n", status, category, message);
}

static void *symbol(void *library, const char *name) {
    void *f = dlsym(library, name);
    if (!f) {
        fprintf(stderr, "master: %s is missing from the library\n", name);
        exit(2);
    }
    return f;
}

#define MAX_N 64
#define MAX_INSTANCES 8
#define MAX_STATES 8

static double now_s(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static size_t read_refs(char **rest, VR *vr) {
    size_t n = strtoul(*rest, rest, 10);
    if (n > MAX_N) n = MAX_N;
    for (size_t i = 0; i < n; i++) vr[i] = (VR)strtoul(*rest, rest, 10);
    return n;
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: master LIBRARY GUID < script\n");
        return 2;
    }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "master: cannot load %s: %s\n", argv[1], dlerror());
        return 2;
    }
    F.instantiate = symbol(library, "fmi2Instantiate");
    F.free_instance = symbol(library, "fmi2FreeInstance");
    F.setup = symbol(library, "fmi2SetupExperiment");
    F.enter = symbol(library, "fmi2EnterInitializationMode");
    F.exit_init = symbol(library, "fmi2ExitInitializationMode");
    F.terminate = symbol(library, "fmi2Terminate");
    F.reset = symbol(library, "fmi2Reset");
    F.get_real = symbol(library, "fmi2GetReal");
    F.set_real = symbol(library, "fmi2SetReal");
    F.get_int = symbol(library, "fmi2GetInteger");
    F.set_int = symbol(library, "fmi2SetInteger");
    F.get_bool = symbol(library, "fmi2GetBoolean");
    F.set_bool = symbol(library, "fmi2SetBoolean");
    F.get_string = symbol(library, "fmi2GetString");
    F.set_string = symbol(library, "fmi2SetString");
    F.do_step = symbol(library, "fmi2DoStep");
    F.get_state = symbol(library, "fmi2GetFMUstate");
    F.set_state = symbol(library, "fmi2SetFMUstate");
    F.free_state = symbol(library, "fmi2FreeFMUstate");
    F.state_size = symbol(library, "fmi2SerializedFMUstateSize");
    F.serialize = symbol(library, "fmi2SerializeFMUstate");
    F.deserialize = symbol(library, "fmi2DeSerializeFMUstate");
    F.real_status = symbol(library, "fmi2GetRealStatus");
    F.bool_status = symbol(library, "fmi2GetBooleanStatus");

    Callbacks callbacks = {logger, calloc, free, NULL, NULL};
    Component instances[MAX_INSTANCES] = {0};
    void *states[MAX_STATES] = {0};
    int n_instances = 0;
    Component c = NULL;
    char line[65536];
    while (fgets(line, sizeof line, stdin)) {
        line[strcspn(line, "\n")] = '\0';
        char command[32] = "";
        int used = 0;
        if (sscanf(line, "%31s %n", command, &used) < 1 || command[0] == '#') continue;
        char *rest = line + used;
        VR vr[MAX_N];
        double real[MAX_N];
        int integer[MAX_N];
        Status status = -1;
        if (!strcmp(command, "inst")) {
            char name[256], uri[4096];
            int logging = 0;
            /* the URI is everything between the name and the last field */
            char *last = strrchr(rest, ' ');
            if (!last || sscanf(rest, "%255s", name) != 1) { printf("inst bad-line\n"); continue; }
            logging = atoi(last + 1);
            char *start = rest + strlen(name) + 1;
            size_t length = (size_t)(last - start);
            if (length >= sizeof uri) length = sizeof uri - 1;
            memcpy(uri, start, length);
            uri[length] = '\0';
            c = F.instantiate(name, 1, argv[2], uri, &callbacks, 0, logging);
            if (c && n_instances < MAX_INSTANCES) instances[n_instances++] = c;
            printf("inst %s\n", c ? "ok" : "null");
            continue;
        } else if (!strcmp(command, "use")) {
            int k = atoi(rest);
            c = (k >= 0 && k < n_instances) ? instances[k] : NULL;
            printf("use %d\n", k);
            continue;
        } else if (!strcmp(command, "setup")) {
            status = F.setup(c, 0, 0.0, strtod(rest, NULL), 0, 0.0);
        } else if (!strcmp(command, "enter")) {
            status = F.enter(c);
        } else if (!strcmp(command, "exit")) {
            status = F.exit_init(c);
        } else if (!strcmp(command, "term")) {
            status = F.terminate(c);
        } else if (!strcmp(command, "reset")) {
            status = F.reset(c);
        } else if (!strcmp(command, "free")) {
            for (int k = 0; k < MAX_STATES; k++) /* FMI: free the states before the instance */
                if (states[k] && c) F.free_state(c, &states[k]);
            F.free_instance(c);
            for (int i = 0; i < n_instances; i++)
                if (instances[i] == c) instances[i] = NULL;
            c = NULL;
            printf("free\n");
            continue;
        } else if (!strcmp(command, "setr")) {
            size_t n = read_refs(&rest, vr);
            for (size_t i = 0; i < n; i++) real[i] = strtod(rest, &rest);
            status = F.set_real(c, vr, n, real);
        } else if (!strcmp(command, "seti") || !strcmp(command, "setb")) {
            size_t n = read_refs(&rest, vr);
            for (size_t i = 0; i < n; i++) integer[i] = (int)strtol(rest, &rest, 10);
            status = (command[3] == 'i' ? F.set_int : F.set_bool)(c, vr, n, integer);
        } else if (!strcmp(command, "getr")) {
            size_t n = read_refs(&rest, vr);
            status = F.get_real(c, vr, n, real);
            printf("getr %d", status);
            for (size_t i = 0; i < n && status <= 1; i++) printf(" %.17g", real[i]);
            printf("\n");
            continue;
        } else if (!strcmp(command, "geti") || !strcmp(command, "getb")) {
            size_t n = read_refs(&rest, vr);
            status = (command[3] == 'i' ? F.get_int : F.get_bool)(c, vr, n, integer);
            printf("%s %d", command, status);
            for (size_t i = 0; i < n && status <= 1; i++) printf(" %d", integer[i]);
            printf("\n");
            continue;
        } else if (!strcmp(command, "sets")) {
            vr[0] = (VR)strtoul(rest, &rest, 10);
            const char *text = *rest == ' ' ? rest + 1 : rest;
            status = F.set_string(c, vr, 1, &text);
        } else if (!strcmp(command, "gets")) {
            vr[0] = (VR)strtoul(rest, &rest, 10);
            const char *text = NULL;
            status = F.get_string(c, vr, 1, &text);
            printf("gets %d %s\n", status, status <= 1 && text ? text : "");
            continue;
        } else if (!strcmp(command, "step")) {
            double t = strtod(rest, &rest);
            double h = strtod(rest, &rest);
            status = F.do_step(c, t, h, 0);
        } else if (!strcmp(command, "save") || !strcmp(command, "restore") || !strcmp(command, "freestate")) {
            int k = atoi(rest);
            if (k < 0 || k >= MAX_STATES) { printf("%s bad-slot\n", command); continue; }
            status = command[0] == 's' ? F.get_state(c, &states[k])
                   : command[0] == 'r' ? F.set_state(c, states[k]) : F.free_state(c, &states[k]);
        } else if (!strcmp(command, "serialize")) {
            int k = (int)strtol(rest, &rest, 10);
            char path[4096];
            size_t size = 0;
            if (k < 0 || k >= MAX_STATES || sscanf(rest, " %4095s", path) != 1) { printf("serialize bad-line\n"); continue; }
            status = F.state_size(c, states[k], &size);
            if (status <= 1) {
                char *bytes = malloc(size ? size : 1);
                status = F.serialize(c, states[k], bytes, size);
                FILE *file = fopen(path, "wb");
                if (file) { fwrite(bytes, 1, size, file); fclose(file); }
                free(bytes);
            }
            printf("serialize %d %zu\n", status, size);
            continue;
        } else if (!strcmp(command, "deserialize")) {
            char path[4096];
            int k = 0;
            if (sscanf(rest, "%4095s %d", path, &k) != 2 || k < 0 || k >= MAX_STATES) { printf("deserialize bad-line\n"); continue; }
            FILE *file = fopen(path, "rb");
            if (!file) { printf("deserialize no-file\n"); continue; }
            fseek(file, 0, SEEK_END);
            long size = ftell(file);
            fseek(file, 0, SEEK_SET);
            char *bytes = malloc(size > 0 ? (size_t)size : 1);
            size_t got = fread(bytes, 1, (size_t)size, file);
            fclose(file);
            status = F.deserialize(c, bytes, got, &states[k]);
            free(bytes);
        } else if (!strcmp(command, "lasttime")) {
            double t = 0.0;
            status = F.real_status(c, 2, &t);
            printf("lasttime %d %.17g\n", status, t);
            continue;
        } else if (!strcmp(command, "terminated")) {
            int flag = 0;
            status = F.bool_status(c, 3, &flag);
            printf("terminated %d %d\n", status, flag);
            continue;
        } else if (!strcmp(command, "time")) {
            int n = (int)strtol(rest, &rest, 10);
            double h = strtod(rest, &rest), t = strtod(rest, &rest);
            double *wall = malloc((size_t)(n > 0 ? n : 1) * sizeof *wall), total = 0.0;
            status = 0;
            for (int k = 0; k < n && status <= 1; k++) {
                double start = now_s();
                status = F.do_step(c, t + k * h, h, 0);
                wall[k] = now_s() - start;
                total += wall[k];
            }
            qsort(wall, (size_t)n, sizeof *wall, by_value);
            printf("time %d %.9g %.9g\n", status, n > 0 ? wall[n / 2] : 0.0, total);
            free(wall);
            continue;
        } else {
            printf("%s unknown-command\n", command);
            continue;
        }
        printf("%s %d\n", command, status);
        fflush(stdout);
    }
    for (int k = 0; k < MAX_STATES; k++)
        for (int i = 0; i < n_instances; i++)
            if (states[k] && instances[i]) { F.free_state(instances[i], &states[k]); break; }
    for (int i = 0; i < n_instances; i++)
        if (instances[i]) F.free_instance(instances[i]);
    dlclose(library);
    return 0;
}
