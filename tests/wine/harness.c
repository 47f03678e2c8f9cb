/*
 * FMI 2.0 Co-Simulation test harness: loads one FMU's shared library, runs it over the inputs of
 * a plan file and prints every output of every step, so that two builds of the same FMU (the
 * Windows DLL under Wine, the Linux .so natively) can be compared value by value.
 *
 *   harness LIBRARY PLAN
 *
 * The same source builds for Windows (x86_64-w64-mingw32-gcc: LoadLibrary/GetProcAddress) and
 * natively (gcc -ldl: dlopen/dlsym). PLAN is a text file of whitespace-separated tokens; reals
 * are the 16 hex digits of their IEEE 754 bits, so no decimal conversion of either C library
 * takes part in the comparison:
 *
 *   guid GUID            the modelDescription's guid
 *   resources URI        fmuResourceLocation (the rest of the line)
 *   start T0  step H     reals; step k runs from T0 + k*H to T0 + (k+1)*H
 *   steps K  snapshot S  K steps; the FMU state is taken before the step S
 *   parameters P         then P times: TYPE VR VALUE (set before initialization)
 *   inputs M             then M times: TYPE VR (TYPE is r, i or b)
 *   outputs N            then N times: TYPE VR
 *   rows                 then K rows of M values
 *
 * Output (stdout): for each step k, after its inputs are set, `P k v1 ... vN` (reals as hex
 * bits, integers and booleans in decimal), then fmi2DoStep. The state taken before step S is
 * serialized (`serialized SIZE FNV1A64`); the run is then repeated from S twice, once after
 * fmi2SetFMUstate of the kept state (`R` lines) and once after fmi2DeSerializeFMUstate of the
 * serialized bytes (`D` lines). Any status other than fmi2OK ends the run with exit code 1 and
 * a message naming the call and the step.
 */
#ifdef _WIN32
/* mingw-w64's own printf and scanf: %zu and PRIx64 as C99 has them. */
#define __USE_MINGW_ANSI_STDIO 1
#endif
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE library_t;
static library_t open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(library_t lib, const char *name) { return (void *)GetProcAddress(lib, name); }
static void close_library(library_t lib) { FreeLibrary(lib); }
static const char *library_error(void) {
    static char text[64];
    snprintf(text, sizeof text, "Windows error %lu", (unsigned long)GetLastError());
    return text;
}
#else
#include <dlfcn.h>
typedef void *library_t;
static library_t open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(library_t lib, const char *name) { return dlsym(lib, name); }
static void close_library(library_t lib) { dlclose(lib); }
static const char *library_error(void) { return dlerror(); }
#endif

/* The FMI 2.0 types this harness uses (fmi2TypesPlatform.h, fmi2FunctionTypes.h). */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef int fmi2Status; /* 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal, 5 Pending */

typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef struct {
    const char *(*GetTypesPlatform)(void);
    const char *(*GetVersion)(void);
    fmi2Component (*Instantiate)(fmi2String, int, fmi2String, fmi2String,
                                 const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    void (*FreeInstance)(fmi2Component);
    fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                                  fmi2Real);
    fmi2Status (*EnterInitializationMode)(fmi2Component);
    fmi2Status (*ExitInitializationMode)(fmi2Component);
    fmi2Status (*Terminate)(fmi2Component);
    fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
    fmi2Status (*GetInteger)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Integer *);
    fmi2Status (*GetBoolean)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Boolean *);
    fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
    fmi2Status (*SetInteger)(fmi2Component, const fmi2ValueReference *, size_t,
                             const fmi2Integer *);
    fmi2Status (*SetBoolean)(fmi2Component, const fmi2ValueReference *, size_t,
                             const fmi2Boolean *);
    fmi2Status (*GetFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*SetFMUstate)(fmi2Component, fmi2FMUstate);
    fmi2Status (*FreeFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*SerializedFMUstateSize)(fmi2Component, fmi2FMUstate, size_t *);
    fmi2Status (*SerializeFMUstate)(fmi2Component, fmi2FMUstate, fmi2Byte *, size_t);
    fmi2Status (*DeSerializeFMUstate)(fmi2Component, const fmi2Byte *, size_t, fmi2FMUstate *);
    fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
} Api;

/* One typed variable: 'r', 'i' or 'b', its value reference, and (parameters, rows) a value. */
typedef struct {
    char type;
    fmi2ValueReference vr;
} Variable;

typedef struct {
    char guid[256];
    char resources[4096];
    double start, step;
    long steps, snapshot;
    long n_parameters, n_inputs, n_outputs;
    Variable *parameters, *inputs, *outputs;
    double *parameter_values; /* reals as values, integers and booleans converted */
    double *rows;             /* steps x n_inputs */
} Plan;

static void fail(const char *format, ...) {
    va_list args;
    va_start(args, format);
    fputs("harness: ", stderr);
    vfprintf(stderr, format, args);
    fputc('\n', stderr);
    va_end(args);
    exit(1);
}

/* The FMU's log callback: MESSAGE is a printf format for the arguments that follow. */
static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list args;
    (void)env;
    fprintf(stderr, "harness: FMU log [%s, status %d, %s]: ", name ? name : "?", status,
            category ? category : "?");
    va_start(args, message);
    if (message) vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static void *load(library_t lib, const char *name) {
    void *address = symbol(lib, name);
    if (!address) fail("the library does not export %s", name);
    return address;
}

static Api load_api(library_t lib) {
    Api api;
    api.GetTypesPlatform = load(lib, "fmi2GetTypesPlatform");
    api.GetVersion = load(lib, "fmi2GetVersion");
    api.Instantiate = load(lib, "fmi2Instantiate");
    api.FreeInstance = load(lib, "fmi2FreeInstance");
    api.SetupExperiment = load(lib, "fmi2SetupExperiment");
    api.EnterInitializationMode = load(lib, "fmi2EnterInitializationMode");
    api.ExitInitializationMode = load(lib, "fmi2ExitInitializationMode");
    api.Terminate = load(lib, "fmi2Terminate");
    api.GetReal = load(lib, "fmi2GetReal");
    api.GetInteger = load(lib, "fmi2GetInteger");
    api.GetBoolean = load(lib, "fmi2GetBoolean");
    api.SetReal = load(lib, "fmi2SetReal");
    api.SetInteger = load(lib, "fmi2SetInteger");
    api.SetBoolean = load(lib, "fmi2SetBoolean");
    api.GetFMUstate = load(lib, "fmi2GetFMUstate");
    api.SetFMUstate = load(lib, "fmi2SetFMUstate");
    api.FreeFMUstate = load(lib, "fmi2FreeFMUstate");
    api.SerializedFMUstateSize = load(lib, "fmi2SerializedFMUstateSize");
    api.SerializeFMUstate = load(lib, "fmi2SerializeFMUstate");
    api.DeSerializeFMUstate = load(lib, "fmi2DeSerializeFMUstate");
    api.DoStep = load(lib, "fmi2DoStep");
    return api;
}

/* ---- plan file ---- */

static void expect_word(FILE *f, const char *word) {
    char token[64];
    if (fscanf(f, "%63s", token) != 1 || strcmp(token, word) != 0)
        fail("plan: expected \"%s\", got \"%s\"", word, feof(f) ? "end of file" : token);
}

static double read_real_bits(FILE *f, const char *what) {
    char token[32];
    if (fscanf(f, "%31s", token) != 1 || strlen(token) != 16)
        fail("plan: %s: expected 16 hex digits", what);
    char *end;
    uint64_t bits = strtoull(token, &end, 16);
    if (*end != '\0') fail("plan: %s: \"%s\" is not hexadecimal", what, token);
    double value;
    memcpy(&value, &bits, sizeof value);
    return value;
}

static long read_count(FILE *f, const char *word) {
    long count;
    expect_word(f, word);
    if (fscanf(f, "%ld", &count) != 1 || count < 0) fail("plan: %s: expected a count", word);
    return count;
}

/* A value of a variable of TYPE: reals as hex bits, integers and booleans in decimal. */
static double read_value(FILE *f, char type, const char *what) {
    if (type == 'r') return read_real_bits(f, what);
    long value;
    if (fscanf(f, "%ld", &value) != 1) fail("plan: %s: expected an integer", what);
    return (double)value;
}

static Variable *read_variables(FILE *f, long n, double *values, const char *what) {
    Variable *variables = calloc((size_t)n + 1, sizeof *variables);
    for (long i = 0; i < n; i++) {
        char type[4];
        if (fscanf(f, "%3s %u", type, &variables[i].vr) != 2 || strlen(type) != 1 ||
            !strchr("rib", type[0]))
            fail("plan: %s %ld: expected TYPE (r, i, b) and a value reference", what, i);
        variables[i].type = type[0];
        if (values) values[i] = read_value(f, type[0], what);
    }
    return variables;
}

static Plan read_plan(const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) fail("cannot open the plan %s", path);
    Plan plan;
    memset(&plan, 0, sizeof plan);
    expect_word(f, "guid");
    if (fscanf(f, "%255s", plan.guid) != 1) fail("plan: no guid");
    expect_word(f, "resources");
    if (fscanf(f, " %4095[^\n]", plan.resources) != 1) fail("plan: no resources");
    expect_word(f, "start");
    plan.start = read_real_bits(f, "start");
    expect_word(f, "step");
    plan.step = read_real_bits(f, "step");
    plan.steps = read_count(f, "steps");
    plan.snapshot = read_count(f, "snapshot");
    if (plan.snapshot >= plan.steps) fail("plan: snapshot %ld >= steps %ld", plan.snapshot, plan.steps);
    plan.n_parameters = read_count(f, "parameters");
    plan.parameter_values = calloc((size_t)plan.n_parameters + 1, sizeof(double));
    plan.parameters = read_variables(f, plan.n_parameters, plan.parameter_values, "parameter");
    plan.n_inputs = read_count(f, "inputs");
    plan.inputs = read_variables(f, plan.n_inputs, NULL, "input");
    plan.n_outputs = read_count(f, "outputs");
    plan.outputs = read_variables(f, plan.n_outputs, NULL, "output");
    expect_word(f, "rows");
    plan.rows = calloc((size_t)(plan.steps * plan.n_inputs) + 1, sizeof(double));
    for (long k = 0; k < plan.steps; k++)
        for (long i = 0; i < plan.n_inputs; i++)
            plan.rows[k * plan.n_inputs + i] = read_value(f, plan.inputs[i].type, "row");
    fclose(f);
    return plan;
}

/* ---- running ---- */

static void check(fmi2Status status, const char *call, long step) {
    if (status != 0) fail("%s returned status %d at step %ld", call, status, step);
}

/* Sets one variable of any type from its value held as a double. */
static void set_value(const Api *api, fmi2Component c, const Variable *v, double value, long k) {
    fmi2Real real = value;
    fmi2Integer integer = (fmi2Integer)value;
    fmi2Boolean boolean = value != 0.0;
    if (v->type == 'r') check(api->SetReal(c, &v->vr, 1, &real), "fmi2SetReal", k);
    if (v->type == 'i') check(api->SetInteger(c, &v->vr, 1, &integer), "fmi2SetInteger", k);
    if (v->type == 'b') check(api->SetBoolean(c, &v->vr, 1, &boolean), "fmi2SetBoolean", k);
}

/* Prints `TAG k v1 ... vN` of the outputs. */
static void print_outputs(const Api *api, fmi2Component c, const Plan *plan, char tag, long k) {
    printf("%c %ld", tag, k);
    for (long i = 0; i < plan->n_outputs; i++) {
        const Variable *v = &plan->outputs[i];
        if (v->type == 'r') {
            fmi2Real value;
            uint64_t bits;
            check(api->GetReal(c, &v->vr, 1, &value), "fmi2GetReal", k);
            memcpy(&bits, &value, sizeof bits);
            printf(" %016" PRIx64, bits);
        } else if (v->type == 'i') {
            fmi2Integer value;
            check(api->GetInteger(c, &v->vr, 1, &value), "fmi2GetInteger", k);
            printf(" %d", value);
        } else {
            fmi2Boolean value;
            check(api->GetBoolean(c, &v->vr, 1, &value), "fmi2GetBoolean", k);
            printf(" %d", value ? 1 : 0);
        }
    }
    putchar('\n');
}

/* Steps FROM..steps-1: inputs of step k, outputs (printed with TAG), fmi2DoStep. When KEEP is
 * not NULL, the state before step `plan->snapshot` is stored there. */
static void run_steps(const Api *api, fmi2Component c, const Plan *plan, long from, char tag,
                      fmi2FMUstate *keep) {
    for (long k = from; k < plan->steps; k++) {
        for (long i = 0; i < plan->n_inputs; i++)
            set_value(api, c, &plan->inputs[i], plan->rows[k * plan->n_inputs + i], k);
        print_outputs(api, c, plan, tag, k);
        if (keep && k == plan->snapshot) check(api->GetFMUstate(c, keep), "fmi2GetFMUstate", k);
        double t = plan->start + (double)k * plan->step;
        check(api->DoStep(c, t, plan->step, 1), "fmi2DoStep", k);
    }
}

/* FNV-1a, 64 bit: a fingerprint of the serialized state to compare across platforms. */
static uint64_t fnv1a64(const fmi2Byte *bytes, size_t size) {
    uint64_t hash = 0xcbf29ce484222325u;
    for (size_t i = 0; i < size; i++) {
        hash ^= (unsigned char)bytes[i];
        hash *= 0x100000001b3u;
    }
    return hash;
}

int main(int argc, char **argv) {
    if (argc != 3) fail("usage: harness LIBRARY PLAN");
    Plan plan = read_plan(argv[2]);
    library_t lib = open_library(argv[1]);
    if (!lib) fail("cannot load %s: %s", argv[1], library_error());
    Api api = load_api(lib);
    printf("platform %s version %s\n", api.GetTypesPlatform(), api.GetVersion());

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = api.Instantiate("harness", 1 /* fmi2CoSimulation */, plan.guid,
                                      plan.resources, &callbacks, 0, 0);
    if (!c) fail("fmi2Instantiate returned NULL (resource location %s)", plan.resources);
    for (long i = 0; i < plan.n_parameters; i++)
        set_value(&api, c, &plan.parameters[i], plan.parameter_values[i], -1);
    check(api.SetupExperiment(c, 0, 0.0, plan.start, 0, 0.0), "fmi2SetupExperiment", -1);
    check(api.EnterInitializationMode(c), "fmi2EnterInitializationMode", -1);
    check(api.ExitInitializationMode(c), "fmi2ExitInitializationMode", -1);

    fmi2FMUstate kept = NULL, restored = NULL;
    run_steps(&api, c, &plan, 0, 'P', &kept);
    size_t size = 0;
    check(api.SerializedFMUstateSize(c, kept, &size), "fmi2SerializedFMUstateSize", plan.snapshot);
    fmi2Byte *bytes = malloc(size + 1);
    check(api.SerializeFMUstate(c, kept, bytes, size), "fmi2SerializeFMUstate", plan.snapshot);
    printf("serialized %zu %016" PRIx64 "\n", size, fnv1a64(bytes, size));

    check(api.SetFMUstate(c, kept), "fmi2SetFMUstate", plan.snapshot);
    run_steps(&api, c, &plan, plan.snapshot, 'R', NULL);
    check(api.DeSerializeFMUstate(c, bytes, size, &restored), "fmi2DeSerializeFMUstate",
          plan.snapshot);
    check(api.SetFMUstate(c, restored), "fmi2SetFMUstate", plan.snapshot);
    run_steps(&api, c, &plan, plan.snapshot, 'D', NULL);

    check(api.FreeFMUstate(c, &kept), "fmi2FreeFMUstate", -1);
    check(api.FreeFMUstate(c, &restored), "fmi2FreeFMUstate", -1);
    check(api.Terminate(c), "fmi2Terminate", -1);
    api.FreeInstance(c);
    free(bytes);
    close_library(lib);
    printf("end\n");
    return 0;
}
