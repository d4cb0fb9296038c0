/* FootProsthesis.fmu: the native FMI 2.0 co-simulation library.
 *
 * The foot model itself is footenv's Python code, packed in the FMU's resources
 * folder. fmi2Instantiate starts it as a worker process (the Python interpreter
 * recorded when the FMU was built, or $FOOTENV_FMU_PYTHON) connected by a socket
 * pair; every FMI call is one request and one reply on it (frames described in
 * footenv/fmu/worker.py, op numbers below). So no Python runs in the master's
 * process: no libpython to preload, no interpreter to find its home, nothing
 * left to finalise at exit, and a crash of the worker costs this instance only
 * (fmi2Fatal), never the master.
 *
 * Built by footenv.fmu.build with the definitions of footprosthesis_config.h
 * (FOOT_GUID, FOOT_PYTHON, FOOT_WORKER_SCRIPT).
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "fmi2.h"
#include "footprosthesis_config.h"

extern char **environ;

enum {
    OP_HELLO, OP_QUIT, OP_SETUP, OP_ENTER_INIT, OP_EXIT_INIT, OP_TERMINATE, OP_RESET, OP_DO_STEP,
    OP_GET_REAL, OP_SET_REAL, OP_GET_INTEGER, OP_SET_INTEGER, OP_GET_BOOLEAN, OP_SET_BOOLEAN,
    OP_GET_STRING, OP_SET_STRING, OP_GET_STATE, OP_SET_STATE, OP_STATUS
};

#define WORKER_FD 3
#define STATE_MAGIC "FOOTFMU1"
#define STATE_TAG 0x46535431u

typedef struct {
    unsigned char *data;
    size_t len, cap;
} Buffer;

typedef struct {
    char *name;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    int logging_on;
    unsigned categories;       /* enabled debug categories (bit per CATEGORIES entry) */
    int fd;
    pid_t pid;
    char *gone;                /* why the worker is gone; every call is then fmi2Fatal */
    Buffer out, in;            /* request being built, last reply */
    size_t in_at;              /* read position in the last reply */
    int in_bad;                /* the reply was shorter than its reader expected */
    char *strings;             /* storage of the strings fmi2GetString returned */
    const char **string_ptrs;
} Instance;

typedef struct {
    unsigned tag;
    size_t len;
    unsigned char *data;
} State;

static const char *const CATEGORIES[] = {"logStatusWarning", "logStatusError", "logStatusFatal", "logAll"};
#define N_CATEGORIES (sizeof CATEGORIES / sizeof CATEGORIES[0])

/* ------------------------------------------------------------------ logging */
static const char *category_of(fmi2Status status) {
    switch (status) {
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard:
    case fmi2Error: return "logStatusError";
    case fmi2Fatal: return "logStatusFatal";
    default: return "logAll";
    }
}

static int category_enabled(const Instance *inst, const char *category) {
    for (size_t i = 0; i < N_CATEGORIES; i++)
        if (strcmp(CATEGORIES[i], category) == 0) return (inst->categories >> i) & 1u;
    return 0;
}

/* Warnings, errors and fatal messages always go to the master's logger (they are
 * not debug logging); information only with logging on and its category enabled.
 * With logging off, errors and fatal messages also go to stderr, so that no
 * failure is silent. */
static void emit(const Instance *inst, fmi2Status status, const char *message) {
    const char *category = category_of(status);
    int deliver = status != fmi2OK || (inst->logging_on && category_enabled(inst, category));
    if (deliver && inst->logger)
        inst->logger(inst->environment, inst->name ? inst->name : "FootProsthesis", status, category,
                     "%s", message);
    if (status >= fmi2Error && (!inst->logging_on || !inst->logger))
        fprintf(stderr, "FootProsthesis %s: %s\n", inst->name ? inst->name : "", message);
}

static void logf_(const Instance *inst, fmi2Status status, const char *format, ...)
    __attribute__((format(printf, 3, 4)));

static void logf_(const Instance *inst, fmi2Status status, const char *format, ...) {
    char message[2048];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    emit(inst, status, message);
}

/* ------------------------------------------------------------------ buffers */
static int reserve(Buffer *b, size_t extra) {
    if (b->len + extra <= b->cap) return 1;
    size_t cap = b->cap ? b->cap : 256;
    while (cap < b->len + extra) cap *= 2;
    unsigned char *data = realloc(b->data, cap);
    if (!data) return 0;
    b->data = data;
    b->cap = cap;
    return 1;
}

static int put(Buffer *b, const void *data, size_t size) {
    if (!reserve(b, size)) return 0;
    if (size) memcpy(b->data + b->len, data, size);
    b->len += size;
    return 1;
}

static int put_u32(Buffer *b, uint32_t value) { return put(b, &value, sizeof value); }
static int put_i32(Buffer *b, int32_t value) { return put(b, &value, sizeof value); }
static int put_f64(Buffer *b, double value) { return put(b, &value, sizeof value); }

static void begin(Instance *inst, unsigned char op) {
    inst->out.len = 0;
    put_u32(&inst->out, 0); /* length, filled in by transact */
    put(&inst->out, &op, 1);
}

static int take(Instance *inst, void *into, size_t size) {
    if (inst->in_at + size > inst->in.len) {
        inst->in_bad = 1;
        memset(into, 0, size);
        return 0;
    }
    memcpy(into, inst->in.data + inst->in_at, size);
    inst->in_at += size;
    return 1;
}

static uint32_t take_u32(Instance *inst) { uint32_t v; take(inst, &v, sizeof v); return v; }

/* -------------------------------------------------------------- the worker */
static void describe_exit(int wstatus, char *text, size_t size) {
    if (WIFEXITED(wstatus))
        snprintf(text, size, "exited with code %d", WEXITSTATUS(wstatus));
    else if (WIFSIGNALED(wstatus))
        snprintf(text, size, "was killed by signal %d (%s)", WTERMSIG(wstatus), strsignal(WTERMSIG(wstatus)));
    else
        snprintf(text, size, "stopped");
}

/* Wait up to timeout_ms for the worker to exit, then kill it; describe how it ended. */
static void reap(Instance *inst, int timeout_ms, char *text, size_t size) {
    snprintf(text, size, "ended");
    if (inst->pid <= 0) return;
    int wstatus = 0;
    for (int waited = 0;; waited += 5) {
        pid_t r = waitpid(inst->pid, &wstatus, WNOHANG);
        if (r == inst->pid) { describe_exit(wstatus, text, size); break; }
        if (r < 0) { snprintf(text, size, "ended (its exit status was collected elsewhere)"); break; }
        if (waited >= timeout_ms) {
            kill(inst->pid, SIGKILL);
            if (waitpid(inst->pid, &wstatus, 0) == inst->pid) describe_exit(wstatus, text, size);
            strncat(text, " (killed: it did not quit in time)", size - strlen(text) - 1);
            break;
        }
        struct timespec pause = {0, 5 * 1000 * 1000};
        nanosleep(&pause, NULL);
    }
    inst->pid = 0;
}

static void worker_gone(Instance *inst, const char *what) {
    char how[256];
    if (inst->fd >= 0) { close(inst->fd); inst->fd = -1; }
    reap(inst, 2000, how, sizeof how);
    char message[1024];
    snprintf(message, sizeof message, "the Python worker process %s (%s); this instance can only be freed "
             "(its own messages, if any, are on stderr)", how, what);
    free(inst->gone);
    inst->gone = strdup(message);
    emit(inst, fmi2Fatal, inst->gone ? inst->gone : "the Python worker process is gone");
}

static int send_all(int fd, const unsigned char *data, size_t size) {
    while (size) {
        ssize_t n = send(fd, data, size, MSG_NOSIGNAL);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return 0;
        data += n;
        size -= (size_t)n;
    }
    return 1;
}

static int recv_all(int fd, unsigned char *data, size_t size) {
    while (size) {
        ssize_t n = recv(fd, data, size, 0);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return 0;
        data += n;
        size -= (size_t)n;
    }
    return 1;
}

/* Read one reply; deliver its log records; return its status (fmi2Fatal if the worker is gone). */
static fmi2Status receive_reply(Instance *inst, const char *call) {
    uint32_t size;
    if (!recv_all(inst->fd, (unsigned char *)&size, sizeof size)) {
        char what[128];
        snprintf(what, sizeof what, "no reply to %s", call);
        worker_gone(inst, what);
        return fmi2Fatal;
    }
    inst->in.len = 0;
    if (!reserve(&inst->in, size) || !recv_all(inst->fd, inst->in.data, size)) {
        worker_gone(inst, "its reply broke off");
        return fmi2Fatal;
    }
    inst->in.len = size;
    inst->in_at = 0;
    inst->in_bad = 0;
    unsigned char status = 0;
    take(inst, &status, 1);
    uint32_t count = take_u32(inst);
    for (uint32_t i = 0; i < count && !inst->in_bad; i++) {
        unsigned char level = 0;
        take(inst, &level, 1);
        uint32_t length = take_u32(inst);
        if (inst->in_at + length > inst->in.len) { inst->in_bad = 1; break; }
        char *text = malloc(length + 1);
        if (!text) break;
        memcpy(text, inst->in.data + inst->in_at, length);
        text[length] = '\0';
        inst->in_at += length;
        emit(inst, (fmi2Status)level, text);
        free(text);
    }
    if (inst->in_bad || status > fmi2Fatal) {
        logf_(inst, fmi2Error, "%s: the worker's reply is malformed", call);
        return fmi2Error;
    }
    return (fmi2Status)status;
}

/* Send the request built in inst->out and read the reply. */
static fmi2Status transact(Instance *inst, const char *call) {
    if (inst->gone) {
        logf_(inst, fmi2Fatal, "%s: %s", call, inst->gone);
        return fmi2Fatal;
    }
    if (inst->out.len < 5) {
        logf_(inst, fmi2Error, "%s: out of memory", call);
        return fmi2Error;
    }
    uint32_t size = (uint32_t)(inst->out.len - 4);
    memcpy(inst->out.data, &size, sizeof size);
    if (!send_all(inst->fd, inst->out.data, inst->out.len)) {
        char what[128];
        snprintf(what, sizeof what, "it stopped accepting requests at %s: %s", call, strerror(errno));
        worker_gone(inst, what);
        return fmi2Fatal;
    }
    return receive_reply(inst, call);
}

/* ----------------------------------------------------------- resource URI */
static int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* The folder of a file URI (RFC 8089): file:/p, file:///p, file://localhost/p, with
 * %XX escapes decoded and any trailing slash dropped; a plain absolute path is taken
 * as it is. Returns a malloc'd path, or NULL with *why set. */
static char *uri_to_path(const char *uri, const char **why) {
    const char *p = uri;
    if (!uri || !*uri) { *why = "it is empty"; return NULL; }
    if (strncasecmp(p, "file:", 5) == 0) {
        p += 5;
        if (strncmp(p, "//", 2) == 0) {
            p += 2;
            const char *slash = strchr(p, '/');
            if (!slash) { *why = "it has no path after the host"; return NULL; }
            size_t host = (size_t)(slash - p);
            if (host && !(host == 9 && strncasecmp(p, "localhost", 9) == 0)) {
                *why = "its host is not empty or localhost (a folder on another machine)";
                return NULL;
            }
            p = slash;
        }
    }
    if (*p != '/') { *why = "its path is not absolute"; return NULL; }
    char *path = malloc(strlen(p) + 1), *q = path;
    if (!path) { *why = "out of memory"; return NULL; }
    for (; *p; p++) {
        if (*p == '%' && hex_value(p[1]) >= 0 && hex_value(p[2]) >= 0) {
            *q++ = (char)(hex_value(p[1]) * 16 + hex_value(p[2]));
            p += 2;
        } else if (*p == '?' || *p == '#') {
            break;
        } else {
            *q++ = *p;
        }
    }
    *q = '\0';
    while (q - path > 1 && q[-1] == '/') *--q = '\0';
    return path;
}

/* ------------------------------------------------------------ common calls */
FMI2_EXPORT const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
FMI2_EXPORT const char *fmi2GetVersion(void) { return fmi2Version; }

#define INSTANCE(call)                                                     \
    Instance *inst = (Instance *)c;                                        \
    if (!inst) return fmi2Error;                                           \
    (void)call

#define REQUIRE_ARRAY(call, ptr, n)                                        \
    if ((n) > 0 && !(ptr)) {                                               \
        logf_(inst, fmi2Error, "%s: %s is NULL with %zu elements", call, #ptr, (size_t)(n)); \
        return fmi2Error;                                                  \
    }

FMI2_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                                           const fmi2String categories[]) {
    INSTANCE("fmi2SetDebugLogging");
    REQUIRE_ARRAY("fmi2SetDebugLogging", categories, nCategories);
    unsigned enabled = 0;
    for (size_t i = 0; i < nCategories; i++) {
        size_t k = 0;
        while (k < N_CATEGORIES && (!categories[i] || strcmp(categories[i], CATEGORIES[k]) != 0)) k++;
        if (k == N_CATEGORIES) {
            logf_(inst, fmi2Error, "fmi2SetDebugLogging: unknown log category '%s' (the categories are "
                  "logStatusWarning, logStatusError, logStatusFatal, logAll)", categories[i] ? categories[i] : "(null)");
            return fmi2Error;
        }
        enabled |= 1u << k;
    }
    inst->logging_on = loggingOn != fmi2False;
    inst->categories = nCategories ? enabled : (1u << N_CATEGORIES) - 1u;
    return fmi2OK;
}

static void free_instance(Instance *inst) {
    if (!inst) return;
    if (inst->fd >= 0) close(inst->fd);
    char how[256];
    reap(inst, 5000, how, sizeof how);
    free(inst->name);
    free(inst->gone);
    free(inst->out.data);
    free(inst->in.data);
    free(inst->strings);
    free(inst->string_ptrs);
    free(inst);
}

static int start_worker(Instance *inst, const char *resources) {
    const char *python = getenv("FOOTENV_FMU_PYTHON");
    if (!python || !*python) python = FOOT_PYTHON;
    size_t size = strlen(resources) + strlen(FOOT_WORKER_SCRIPT) + 2;
    char *script = malloc(size);
    if (!script) return 0;
    snprintf(script, size, "%s/%s", resources, FOOT_WORKER_SCRIPT);
    struct stat info;
    if (stat(script, &info) != 0) {
        logf_(inst, fmi2Error, "fmi2Instantiate: the resources folder %s has no %s (%s): is "
              "fmuResourceLocation the FMU's resources folder?", resources, FOOT_WORKER_SCRIPT, strerror(errno));
        free(script);
        return 0;
    }
    int sv[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
        logf_(inst, fmi2Error, "fmi2Instantiate: socketpair failed: %s", strerror(errno));
        free(script);
        return 0;
    }
    if (sv[1] == WORKER_FD) { /* dup2 onto itself would keep close-on-exec */
        int moved = fcntl(sv[1], F_DUPFD_CLOEXEC, WORKER_FD + 1);
        close(sv[1]);
        sv[1] = moved;
    }
    char fd_text[16];
    snprintf(fd_text, sizeof fd_text, "%d", WORKER_FD);
    char *argv[] = {(char *)python, "-E", script, fd_text, inst->name, NULL};
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&actions, 2, 1); /* the worker's prints go to stderr */
    posix_spawn_file_actions_adddup2(&actions, sv[1], WORKER_FD);
    int failed = strchr(python, '/') ? posix_spawn(&inst->pid, python, &actions, NULL, argv, environ)
                                     : posix_spawnp(&inst->pid, python, &actions, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&actions);
    close(sv[1]);
    free(script);
    if (failed) {
        inst->pid = 0;
        close(sv[0]);
        logf_(inst, fmi2Error, "fmi2Instantiate: cannot start the Python interpreter %s: %s. Set "
              "FOOTENV_FMU_PYTHON to a Python (3.10 or newer) with numpy, scipy and pymunk.",
              python, strerror(failed));
        return 0;
    }
    inst->fd = sv[0];
    /* the worker announces itself (or says what it lacks) in a first reply */
    fmi2Status status = receive_reply(inst, "the worker's start");
    if (status == fmi2OK) {
        uint32_t length = take_u32(inst);
        if (!inst->in_bad && inst->in_at + length <= inst->in.len)
            logf_(inst, fmi2OK, "fmi2Instantiate: Python worker %d started: %.*s", (int)inst->pid, (int)length,
                  (const char *)inst->in.data + inst->in_at);
        return 1;
    }
    if (status != fmi2Fatal) {
        if (inst->fd >= 0) { close(inst->fd); inst->fd = -1; }
        char how[256];
        reap(inst, 5000, how, sizeof how);
    }
    logf_(inst, fmi2Error, "fmi2Instantiate: the Python worker (%s) could not start; see the message above",
          python);
    return 0;
}

FMI2_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                          fmi2String fmuResourceLocation,
                                          const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                                          fmi2Boolean loggingOn) {
    (void)visible;
    Instance *inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    inst->fd = -1;
    inst->name = strdup(instanceName ? instanceName : "FootProsthesis");
    inst->logger = functions ? functions->logger : NULL;
    inst->environment = functions ? functions->componentEnvironment : NULL;
    inst->logging_on = loggingOn != fmi2False;
    inst->categories = (1u << N_CATEGORIES) - 1u;
    if (!inst->name) { free(inst); return NULL; }
    if (fmuType != fmi2CoSimulation) {
        logf_(inst, fmi2Error, "fmi2Instantiate: fmuType %d: FootProsthesis is a co-simulation FMU only "
              "(fmi2CoSimulation = 1)", (int)fmuType);
        free_instance(inst);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, FOOT_GUID) != 0) {
        logf_(inst, fmi2Error, "fmi2Instantiate: GUID %s is not this FMU's %s (modelDescription.xml and "
              "binary from different builds?)", fmuGUID ? fmuGUID : "(null)", FOOT_GUID);
        free_instance(inst);
        return NULL;
    }
    const char *why = NULL;
    char *resources = uri_to_path(fmuResourceLocation, &why);
    if (!resources) {
        logf_(inst, fmi2Error, "fmi2Instantiate: fmuResourceLocation '%s' is not a local file URI "
              "(file:///path, file:/path or file://localhost/path): %s",
              fmuResourceLocation ? fmuResourceLocation : "(null)", why);
        free_instance(inst);
        return NULL;
    }
    int started = start_worker(inst, resources);
    free(resources);
    if (!started) {
        free_instance(inst);
        return NULL;
    }
    return inst;
}

FMI2_EXPORT void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = (Instance *)c;
    if (!inst) return;
    if (!inst->gone && inst->fd >= 0) {
        begin(inst, OP_QUIT);
        uint32_t size = (uint32_t)(inst->out.len - 4);
        memcpy(inst->out.data, &size, sizeof size);
        if (send_all(inst->fd, inst->out.data, inst->out.len)) {
            uint32_t length;
            if (recv_all(inst->fd, (unsigned char *)&length, sizeof length) && reserve(&inst->in, length))
                recv_all(inst->fd, inst->in.data, length);
        }
    }
    free_instance(inst);
}

static fmi2Status simple(fmi2Component c, unsigned char op, const char *call) {
    INSTANCE(call);
    begin(inst, op);
    return transact(inst, call);
}

FMI2_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                           fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    INSTANCE("fmi2SetupExperiment");
    begin(inst, OP_SETUP);
    put_i32(&inst->out, toleranceDefined);
    put_f64(&inst->out, tolerance);
    put_f64(&inst->out, startTime);
    put_i32(&inst->out, stopTimeDefined);
    put_f64(&inst->out, stopTime);
    return transact(inst, "fmi2SetupExperiment");
}

FMI2_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return simple(c, OP_ENTER_INIT, "fmi2EnterInitializationMode");
}
FMI2_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    return simple(c, OP_EXIT_INIT, "fmi2ExitInitializationMode");
}
FMI2_EXPORT fmi2Status fmi2Terminate(fmi2Component c) { return simple(c, OP_TERMINATE, "fmi2Terminate"); }
FMI2_EXPORT fmi2Status fmi2Reset(fmi2Component c) { return simple(c, OP_RESET, "fmi2Reset"); }

/* ------------------------------------------------------------- variables */
static void put_refs(Instance *inst, const fmi2ValueReference vr[], size_t nvr) {
    put_u32(&inst->out, (uint32_t)nvr);
    put(&inst->out, vr, nvr * sizeof *vr);
}

static fmi2Status get_values(fmi2Component c, unsigned char op, const char *call, const fmi2ValueReference vr[],
                             size_t nvr, void *values, size_t item) {
    INSTANCE(call);
    REQUIRE_ARRAY(call, vr, nvr);
    REQUIRE_ARRAY(call, values, nvr);
    begin(inst, op);
    put_refs(inst, vr, nvr);
    fmi2Status status = transact(inst, call);
    if (status <= fmi2Warning && !take(inst, values, nvr * item)) {
        logf_(inst, fmi2Error, "%s: the worker's reply is short", call);
        return fmi2Error;
    }
    return status;
}

static fmi2Status set_values(fmi2Component c, unsigned char op, const char *call, const fmi2ValueReference vr[],
                             size_t nvr, const void *values, size_t item) {
    INSTANCE(call);
    REQUIRE_ARRAY(call, vr, nvr);
    REQUIRE_ARRAY(call, values, nvr);
    begin(inst, op);
    put_refs(inst, vr, nvr);
    put(&inst->out, values, nvr * item);
    return transact(inst, call);
}

FMI2_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return get_values(c, OP_GET_REAL, "fmi2GetReal", vr, nvr, value, sizeof *value);
}
FMI2_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2Integer value[]) {
    return get_values(c, OP_GET_INTEGER, "fmi2GetInteger", vr, nvr, value, sizeof *value);
}
FMI2_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2Boolean value[]) {
    return get_values(c, OP_GET_BOOLEAN, "fmi2GetBoolean", vr, nvr, value, sizeof *value);
}
FMI2_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                   const fmi2Real value[]) {
    return set_values(c, OP_SET_REAL, "fmi2SetReal", vr, nvr, value, sizeof *value);
}
FMI2_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Integer value[]) {
    return set_values(c, OP_SET_INTEGER, "fmi2SetInteger", vr, nvr, value, sizeof *value);
}
FMI2_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2Boolean value[]) {
    return set_values(c, OP_SET_BOOLEAN, "fmi2SetBoolean", vr, nvr, value, sizeof *value);
}

FMI2_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     fmi2String value[]) {
    INSTANCE("fmi2GetString");
    REQUIRE_ARRAY("fmi2GetString", vr, nvr);
    REQUIRE_ARRAY("fmi2GetString", value, nvr);
    begin(inst, OP_GET_STRING);
    put_refs(inst, vr, nvr);
    fmi2Status status = transact(inst, "fmi2GetString");
    if (status > fmi2Warning) return status;
    /* the strings stay valid until the next fmi2GetString on this instance */
    free(inst->strings);
    free(inst->string_ptrs);
    inst->strings = malloc(inst->in.len - inst->in_at + nvr + 1);
    inst->string_ptrs = malloc((nvr + 1) * sizeof *inst->string_ptrs);
    if (!inst->strings || !inst->string_ptrs) {
        logf_(inst, fmi2Error, "fmi2GetString: out of memory");
        return fmi2Error;
    }
    char *q = inst->strings;
    for (size_t i = 0; i < nvr; i++) {
        uint32_t length = take_u32(inst);
        if (inst->in_bad || inst->in_at + length > inst->in.len) {
            logf_(inst, fmi2Error, "fmi2GetString: the worker's reply is short");
            return fmi2Error;
        }
        memcpy(q, inst->in.data + inst->in_at, length);
        inst->in_at += length;
        q[length] = '\0';
        value[i] = inst->string_ptrs[i] = q;
        q += length + 1;
    }
    return status;
}

FMI2_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                     const fmi2String value[]) {
    INSTANCE("fmi2SetString");
    REQUIRE_ARRAY("fmi2SetString", vr, nvr);
    REQUIRE_ARRAY("fmi2SetString", value, nvr);
    begin(inst, OP_SET_STRING);
    put_refs(inst, vr, nvr);
    for (size_t i = 0; i < nvr; i++) {
        if (!value[i]) {
            logf_(inst, fmi2Error, "fmi2SetString: value[%zu] (value reference %u) is NULL", i, vr[i]);
            return fmi2Error;
        }
        size_t length = strlen(value[i]);
        put_u32(&inst->out, (uint32_t)length);
        put(&inst->out, value[i], length);
    }
    return transact(inst, "fmi2SetString");
}

/* ------------------------------------------------------------------ step */
FMI2_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                  fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    INSTANCE("fmi2DoStep");
    begin(inst, OP_DO_STEP);
    put_f64(&inst->out, currentCommunicationPoint);
    put_f64(&inst->out, communicationStepSize);
    put_i32(&inst->out, noSetFMUStatePriorToCurrentPoint);
    return transact(inst, "fmi2DoStep");
}

FMI2_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) {
    INSTANCE("fmi2CancelStep");
    logf_(inst, fmi2Error, "fmi2CancelStep: fmi2DoStep never returns fmi2Pending here (canRunAsynchronuously "
          "is false), so there is no step to cancel");
    return fmi2Error;
}

static fmi2Status query_status(Instance *inst, const char *call, double *last_time, int *terminated) {
    begin(inst, OP_STATUS);
    fmi2Status status = transact(inst, call);
    if (status <= fmi2Warning) {
        take(inst, last_time, sizeof *last_time);
        int32_t flag = 0;
        take(inst, &flag, sizeof flag);
        *terminated = flag;
    }
    return status;
}

static fmi2Status no_status(Instance *inst, const char *call, int kind) {
    logf_(inst, fmi2Discard, "%s: status kind %d is not available (fmi2DoStep never returns fmi2Pending; "
          "fmi2GetRealStatus gives fmi2LastSuccessfulTime, fmi2GetBooleanStatus gives fmi2Terminated)", call, kind);
    return fmi2Discard;
}

FMI2_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    INSTANCE("fmi2GetStatus");
    (void)value;
    return no_status(inst, "fmi2GetStatus", (int)s);
}

FMI2_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    INSTANCE("fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime || !value) return no_status(inst, "fmi2GetRealStatus", (int)s);
    int terminated = 0;
    return query_status(inst, "fmi2GetRealStatus", value, &terminated);
}

FMI2_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    INSTANCE("fmi2GetIntegerStatus");
    (void)value;
    return no_status(inst, "fmi2GetIntegerStatus", (int)s);
}

FMI2_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    INSTANCE("fmi2GetBooleanStatus");
    if (s != fmi2Terminated || !value) return no_status(inst, "fmi2GetBooleanStatus", (int)s);
    double last_time = 0.0;
    int terminated = 0;
    fmi2Status status = query_status(inst, "fmi2GetBooleanStatus", &last_time, &terminated);
    if (status <= fmi2Warning) *value = terminated ? fmi2True : fmi2False;
    return status;
}

FMI2_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    INSTANCE("fmi2GetStringStatus");
    (void)value;
    return no_status(inst, "fmi2GetStringStatus", (int)s);
}

static fmi2Status unsupported(fmi2Component c, const char *call, const char *capability) {
    INSTANCE(call);
    logf_(inst, fmi2Error, "%s: not supported (%s is false in modelDescription.xml)", call, capability);
    return fmi2Error;
}

FMI2_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                   const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs");
}
FMI2_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                    const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder > 0");
}
FMI2_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                                    size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                                    size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative");
}

/* ----------------------------------------------------------------- state */
static State *as_state(Instance *inst, const char *call, fmi2FMUstate s) {
    State *state = (State *)s;
    if (!state || state->tag != STATE_TAG) {
        logf_(inst, fmi2Error, "%s: not an FMU state of FootProsthesis (NULL, freed, or another FMU's)", call);
        return NULL;
    }
    return state;
}

FMI2_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    INSTANCE("fmi2GetFMUstate");
    REQUIRE_ARRAY("fmi2GetFMUstate", FMUstate, 1);
    begin(inst, OP_GET_STATE);
    fmi2Status status = transact(inst, "fmi2GetFMUstate");
    if (status > fmi2Warning) return status;
    uint32_t length = take_u32(inst);
    if (inst->in_bad || inst->in_at + length > inst->in.len) {
        logf_(inst, fmi2Error, "fmi2GetFMUstate: the worker's reply is short");
        return fmi2Error;
    }
    State *state = *FMUstate ? as_state(inst, "fmi2GetFMUstate", *FMUstate) : calloc(1, sizeof *state);
    if (!state) return fmi2Error;
    unsigned char *data = realloc(state->data, length ? length : 1);
    if (!data) {
        if (!*FMUstate) free(state);
        logf_(inst, fmi2Error, "fmi2GetFMUstate: out of memory for a state of %u bytes", length);
        return fmi2Error;
    }
    memcpy(data, inst->in.data + inst->in_at, length);
    state->tag = STATE_TAG;
    state->data = data;
    state->len = length;
    *FMUstate = state;
    return status;
}

FMI2_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    INSTANCE("fmi2SetFMUstate");
    State *state = as_state(inst, "fmi2SetFMUstate", FMUstate);
    if (!state) return fmi2Error;
    begin(inst, OP_SET_STATE);
    put_u32(&inst->out, (uint32_t)state->len);
    put(&inst->out, state->data, state->len);
    return transact(inst, "fmi2SetFMUstate");
}

FMI2_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    INSTANCE("fmi2FreeFMUstate");
    if (!FMUstate || !*FMUstate) return fmi2OK;
    State *state = as_state(inst, "fmi2FreeFMUstate", *FMUstate);
    if (!state) return fmi2Error;
    state->tag = 0;
    free(state->data);
    free(state);
    *FMUstate = NULL;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    INSTANCE("fmi2SerializedFMUstateSize");
    REQUIRE_ARRAY("fmi2SerializedFMUstateSize", size, 1);
    State *state = as_state(inst, "fmi2SerializedFMUstateSize", FMUstate);
    if (!state) return fmi2Error;
    *size = state->len;
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                             size_t size) {
    INSTANCE("fmi2SerializeFMUstate");
    State *state = as_state(inst, "fmi2SerializeFMUstate", FMUstate);
    if (!state) return fmi2Error;
    REQUIRE_ARRAY("fmi2SerializeFMUstate", serializedState, size);
    if (size < state->len) {
        logf_(inst, fmi2Error, "fmi2SerializeFMUstate: size %zu is smaller than the state's %zu bytes "
              "(fmi2SerializedFMUstateSize)", size, state->len);
        return fmi2Error;
    }
    memcpy(serializedState, state->data, state->len);
    return fmi2OK;
}

FMI2_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                               fmi2FMUstate *FMUstate) {
    INSTANCE("fmi2DeSerializeFMUstate");
    REQUIRE_ARRAY("fmi2DeSerializeFMUstate", serializedState, size);
    REQUIRE_ARRAY("fmi2DeSerializeFMUstate", FMUstate, 1);
    if (size < strlen(STATE_MAGIC) || memcmp(serializedState, STATE_MAGIC, strlen(STATE_MAGIC)) != 0) {
        logf_(inst, fmi2Error, "fmi2DeSerializeFMUstate: these %zu bytes are not a serialised FootProsthesis "
              "state (they do not start with " STATE_MAGIC ")", size);
        return fmi2Error;
    }
    State *state = calloc(1, sizeof *state);
    unsigned char *data = malloc(size);
    if (!state || !data) {
        free(state);
        free(data);
        logf_(inst, fmi2Error, "fmi2DeSerializeFMUstate: out of memory");
        return fmi2Error;
    }
    memcpy(data, serializedState, size);
    state->tag = STATE_TAG;
    state->data = data;
    state->len = size;
    *FMUstate = state;
    return fmi2OK;
}
