/* A co-simulation master in plain C against the FMI 2.0 C API: loads the plant and
 * controller units' shared libraries (dlopen on Linux, LoadLibrary on Windows), wires
 * plant outputs 1..n to controller inputs 0..n-1 and controller output n to the plant's
 * input 0 (flexlink's value references for a state-fed controller), steps both STEPS
 * times by STEP_S and prints "t,u,theta" per step (%.17g). The same source built for
 * both platforms lets the Wine check compare the win64 binaries with the linux64 ones.
 * Usage: fmu_loop PLANT_LIB PLANT_GUID PLANT_RESOURCES_URI CTRL_LIB CTRL_GUID
 *                 CTRL_RESOURCES_URI N_STATES STEPS STEP_S */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE Library;
static Library open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(Library lib, const char *name) { return (void *)GetProcAddress(lib, name); }
#else
#include <dlfcn.h>
typedef void *Library;
static Library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(Library lib, const char *name) { return dlsym(lib, name); }
#endif

/* The FMI 2.0 types this master uses (FMI 2.0.4 standard, section 2.1). */
typedef void *Component;
typedef unsigned int ValueReference;
typedef int Status; /* 0 = fmi2OK */
typedef struct {
    void (*logger)(void *, const char *, Status, const char *, const char *, ...);
    void *(*allocate)(size_t, size_t);
    void (*release)(void *);
    void (*step_finished)(void *, Status);
    void *environment;
} Callbacks;
typedef Component (*Instantiate)(const char *, int, const char *, const char *, const Callbacks *,
                                 int, int);
typedef Status (*SetupExperiment)(Component, int, double, double, int, double);
typedef Status (*Simple)(Component);
typedef Status (*Reals)(Component, const ValueReference *, size_t, double *);
typedef Status (*SetReals)(Component, const ValueReference *, size_t, const double *);
typedef Status (*DoStep)(Component, double, double, int);
typedef void (*FreeInstance)(Component);

typedef struct {
    Component c;
    SetupExperiment setup;
    Simple enter, exit, terminate;
    Reals get;
    SetReals set;
    DoStep step;
    FreeInstance release;
} Unit;

static void logger(void *env, const char *name, Status status, const char *category,
                   const char *message, ...) {
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s %d %s] ", name, status, category);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static void *allocate(size_t n, size_t size) { return calloc(n, size); }

#define NEED(cond, ...) do { if (!(cond)) { fprintf(stderr, __VA_ARGS__); fputc('\n', stderr); exit(1); } } while (0)

static void *must(Library lib, const char *name) {
    void *f = symbol(lib, name);
    NEED(f, "the unit does not export %s", name);
    return f;
}

static Unit load(const char *path, const char *name, const char *guid, const char *resources,
                 const Callbacks *callbacks) {
    Library lib = open_library(path);
    NEED(lib, "cannot load %s", path);
    Unit u;
    Instantiate instantiate = (Instantiate)must(lib, "fmi2Instantiate");
    u.setup = (SetupExperiment)must(lib, "fmi2SetupExperiment");
    u.enter = (Simple)must(lib, "fmi2EnterInitializationMode");
    u.exit = (Simple)must(lib, "fmi2ExitInitializationMode");
    u.terminate = (Simple)must(lib, "fmi2Terminate");
    u.get = (Reals)must(lib, "fmi2GetReal");
    u.set = (SetReals)must(lib, "fmi2SetReal");
    u.step = (DoStep)must(lib, "fmi2DoStep");
    u.release = (FreeInstance)must(lib, "fmi2FreeInstance");
    u.c = instantiate(name, 1 /* fmi2CoSimulation */, guid, resources, callbacks, 0, 0);
    NEED(u.c, "%s: fmi2Instantiate refused", name);
    NEED(u.setup(u.c, 0, 0.0, 0.0, 0, 0.0) == 0, "%s: fmi2SetupExperiment", name);
    NEED(u.enter(u.c) == 0 && u.exit(u.c) == 0, "%s: initialization", name);
    return u;
}

int main(int argc, char **argv) {
    NEED(argc == 10, "usage: fmu_loop PLANT_LIB PLANT_GUID PLANT_RESOURCES_URI CTRL_LIB CTRL_GUID "
                     "CTRL_RESOURCES_URI N_STATES STEPS STEP_S");
    Callbacks callbacks = {logger, allocate, free, NULL, NULL};
    Unit plant = load(argv[1], "plant", argv[2], argv[3], &callbacks);
    Unit ctrl = load(argv[4], "controller", argv[5], argv[6], &callbacks);
    size_t n = (size_t)atoi(argv[7]);
    long steps = atol(argv[8]);
    double h = atof(argv[9]);
    NEED(n >= 1 && n <= 16 && steps >= 1 && steps <= 1000000 && h > 0, "bad N_STATES, STEPS or STEP_S");
    ValueReference plant_out[16], ctrl_in[16], tau = 0, u_ref = (ValueReference)n, theta_ref = 1;
    for (size_t i = 0; i < n; i++) {
        plant_out[i] = (ValueReference)(i + 1);
        ctrl_in[i] = (ValueReference)i;
    }
    double x[16], u = 0.0, theta = 0.0;
    for (long k = 0; k < steps; k++) {
        double t = (double)k * h;
        NEED(plant.get(plant.c, plant_out, n, x) == 0, "plant: fmi2GetReal");
        NEED(ctrl.set(ctrl.c, ctrl_in, n, x) == 0, "controller: fmi2SetReal");
        NEED(ctrl.get(ctrl.c, &u_ref, 1, &u) == 0, "controller: fmi2GetReal");
        NEED(plant.set(plant.c, &tau, 1, &u) == 0, "plant: fmi2SetReal");
        NEED(plant.get(plant.c, &theta_ref, 1, &theta) == 0, "plant: theta");
        printf("%.17g,%.17g,%.17g\n", t, u, theta);
        NEED(ctrl.step(ctrl.c, t, h, 1) == 0, "controller: fmi2DoStep at %g", t);
        NEED(plant.step(plant.c, t, h, 1) == 0, "plant: fmi2DoStep at %g", t);
    }
    plant.terminate(plant.c);
    ctrl.terminate(ctrl.c);
    plant.release(plant.c);
    ctrl.release(ctrl.c);
    return 0;
}
