/* A minimal FMI 2.0 Co-Simulation master in C: loads the unzipped pipe_isph FMU with dlopen,
 * binds all 34 fmi2 functions, reads the GUID and value references from modelDescription.xml,
 * and drives it: instantiate, parameters, steps, outputs, FMU state roll-back, serialization,
 * a refused wrong-state call, reset, free.
 *
 *   cc -I<fmpy>/c-code examples/c/fmu_master.c -ldl && ./a.out target/fmu/unzipped
 *
 * Types come from the standard's fmi2FunctionTypes.h (shipped by the fmpy package).
 */
#include "fmi2FunctionTypes.h"

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;
static int errors_logged = 0;

#define EXPECT(cond, ...)                                                                  \
    do {                                                                                   \
        if (!(cond)) {                                                                     \
            fprintf(stderr, "fmu_master.c:%d: FAILED %s: ", __LINE__, #cond);              \
            fprintf(stderr, __VA_ARGS__);                                                  \
            fprintf(stderr, "\n");                                                         \
            failures++;                                                                    \
        }                                                                                  \
    } while (0)

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    char text[4096];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    if (strcmp(message, "%s") != 0) {
        fprintf(stderr, "the FMU passed a format string instead of data: %s\n", message);
        failures++;
    }
    if (status >= fmi2Error) errors_logged++;
    printf("  [%s] %s (status %d): %s\n", instance ? instance : "?", category, (int)status, text);
}

static char *read_file(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    if (fread(s, 1, (size_t)n, f) != (size_t)n) n = 0;
    s[n] = 0;
    fclose(f);
    return s;
}

/* the value of attribute `attr` following `after` in the XML text */
static int attribute(const char *xml, const char *after, const char *attr, char *out, size_t size) {
    const char *p = strstr(xml, after);
    if (!p) return 0;
    char key[128];
    snprintf(key, sizeof key, "%s=\"", attr);
    p = strstr(p, key);
    if (!p) return 0;
    p += strlen(key);
    const char *q = strchr(p, '"');
    if (!q || (size_t)(q - p) >= size) return 0;
    memcpy(out, p, (size_t)(q - p));
    out[q - p] = 0;
    return 1;
}

static fmi2ValueReference vr_of(const char *xml, const char *name) {
    char pattern[160], value[32];
    snprintf(pattern, sizeof pattern, "name=\"%s\"", name);
    if (!attribute(xml, pattern, "valueReference", value, sizeof value)) {
        fprintf(stderr, "no variable %s in modelDescription.xml\n", name);
        exit(1);
    }
    return (fmi2ValueReference)strtoul(value, NULL, 10);
}

#define FUNCTIONS(X)                                                                                   \
    X(GetTypesPlatform) X(GetVersion) X(SetDebugLogging) X(Instantiate) X(FreeInstance)                \
    X(SetupExperiment) X(EnterInitializationMode) X(ExitInitializationMode) X(Terminate) X(Reset)      \
    X(GetReal) X(GetInteger) X(GetBoolean) X(GetString) X(SetReal) X(SetInteger) X(SetBoolean)         \
    X(SetString) X(GetFMUstate) X(SetFMUstate) X(FreeFMUstate) X(SerializedFMUstateSize)               \
    X(SerializeFMUstate) X(DeSerializeFMUstate) X(GetDirectionalDerivative)                            \
    X(SetRealInputDerivatives) X(GetRealOutputDerivatives) X(DoStep) X(CancelStep) X(GetStatus)        \
    X(GetRealStatus) X(GetIntegerStatus) X(GetBooleanStatus) X(GetStringStatus)

struct fmu {
#define FIELD(name) fmi2##name##TYPE *name;
    FUNCTIONS(FIELD)
#undef FIELD
};

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s <unzipped FMU directory>\n", argv[0]);
        return 2;
    }
    char path[4096];
    snprintf(path, sizeof path, "%s/modelDescription.xml", argv[1]);
    char *xml = read_file(path);
    if (!xml) {
        fprintf(stderr, "cannot read %s\n", path);
        return 1;
    }
    char guid[128], identifier[128];
    if (!attribute(xml, "<fmiModelDescription", "guid", guid, sizeof guid) ||
        !attribute(xml, "<CoSimulation", "modelIdentifier", identifier, sizeof identifier)) {
        fprintf(stderr, "no guid or modelIdentifier in %s\n", path);
        return 1;
    }
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", argv[1], identifier);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen %s: %s\n", path, dlerror());
        return 1;
    }
    struct fmu f;
    int bound = 0;
#define BIND(name)                                                                         \
    f.name = (fmi2##name##TYPE *)dlsym(lib, "fmi2" #name);                                 \
    EXPECT(f.name != NULL, "fmi2" #name " is not exported");                              \
    bound += f.name != NULL;
    FUNCTIONS(BIND)
#undef BIND
    printf("bound %d fmi2 functions from %s (FMI %s, platform %s)\n", bound, path, f.GetVersion(), f.GetTypesPlatform());
    if (failures) return 1;

    fmi2ValueReference vr_ppd = vr_of(xml, "particles_per_height");
    fmi2ValueReference vr_length = vr_of(xml, "tube_length");
    fmi2ValueReference vr_valve = vr_of(xml, "valve_opening");
    fmi2ValueReference out_vr[4] = {vr_of(xml, "front_position"), vr_of(xml, "froude_number"),
                                    vr_of(xml, "outflow_rate"), vr_of(xml, "liquid_volume")};
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

    /* a description from another build is refused */
    fmi2Component wrong = f.Instantiate("wrong", fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}", "",
                                        &callbacks, fmi2False, fmi2False);
    EXPECT(wrong == NULL && errors_logged == 1, "a wrong GUID was accepted");
    fmi2Component me = f.Instantiate("me", fmi2ModelExchange, guid, "", &callbacks, fmi2False, fmi2False);
    EXPECT(me == NULL, "Model Exchange was accepted");

    fmi2Component c = f.Instantiate("master", fmi2CoSimulation, guid, "", &callbacks, fmi2False, fmi2False);
    EXPECT(c != NULL, "instantiate failed");
    if (!c) return 1;
    EXPECT(f.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 1.0) == fmi2OK, "setup");
    EXPECT(f.EnterInitializationMode(c) == fmi2OK, "enter init");
    fmi2Integer ppd = 8;
    fmi2Real length = 0.4; /* a short, coarse tube: 8 tube heights, 8 particles across */
    EXPECT(f.SetInteger(c, &vr_ppd, 1, &ppd) == fmi2OK, "set particles_per_height");
    EXPECT(f.SetReal(c, &vr_length, 1, &length) == fmi2OK, "set tube_length");
    EXPECT(f.ExitInitializationMode(c) == fmi2OK, "exit init");

    double t = 0.0, h = 0.02, y[4];
    for (int k = 0; k < 5; k++, t += h) {
        EXPECT(f.DoStep(c, t, h, fmi2True) == fmi2OK, "step at %g", t);
    }
    EXPECT(f.GetReal(c, out_vr, 4, y) == fmi2OK, "get outputs");
    printf("t = %.2f s: front_position = %.4f m, froude_number = %.4f, outflow_rate = %.4e m3/s, liquid_volume = %.4e m3\n",
           t, y[0], y[1], y[2], y[3]);

    /* roll back: the same steps from a saved state give the same outputs, bit for bit */
    fmi2FMUstate state = NULL;
    EXPECT(f.GetFMUstate(c, &state) == fmi2OK && state != NULL, "get state");
    double a[4], b[4], s[4];
    double t_saved = t;
    for (int k = 0; k < 3; k++, t += h) f.DoStep(c, t, h, fmi2True);
    f.GetReal(c, out_vr, 4, a);
    EXPECT(f.SetFMUstate(c, state) == fmi2OK, "set state");
    t = t_saved;
    for (int k = 0; k < 3; k++, t += h) f.DoStep(c, t, h, fmi2True);
    f.GetReal(c, out_vr, 4, b);
    EXPECT(memcmp(a, b, sizeof a) == 0, "roll-back is not bit-identical");

    /* serialize, deserialize, restore, step: the same again */
    size_t size = 0;
    EXPECT(f.SerializedFMUstateSize(c, state, &size) == fmi2OK && size > 0, "size");
    fmi2Byte *bytes = malloc(size);
    EXPECT(f.SerializeFMUstate(c, state, bytes, size) == fmi2OK, "serialize");
    fmi2FMUstate copy = NULL;
    EXPECT(f.DeSerializeFMUstate(c, bytes, size, &copy) == fmi2OK && copy != NULL, "deserialize");
    EXPECT(f.SetFMUstate(c, copy) == fmi2OK, "set deserialized state");
    t = t_saved;
    for (int k = 0; k < 3; k++, t += h) f.DoStep(c, t, h, fmi2True);
    f.GetReal(c, out_vr, 4, s);
    EXPECT(memcmp(a, s, sizeof a) == 0, "serialized round trip is not bit-identical");
    printf("roll-back and serialized round trip (%zu bytes): identical outputs\n", size);

    /* close the valve: an input at a communication point */
    fmi2Real closed = 0.0;
    EXPECT(f.SetReal(c, &vr_valve, 1, &closed) == fmi2OK, "close the valve");
    EXPECT(f.DoStep(c, t, h, fmi2True) == fmi2OK, "step with the valve closed");
    t += h;

    /* a wrong-state call is refused and logged; Reset recovers */
    int before = errors_logged;
    EXPECT(f.EnterInitializationMode(c) == fmi2Error, "EnterInitializationMode accepted after initialisation");
    EXPECT(errors_logged == before + 1, "the refusal was not logged");
    EXPECT(f.DoStep(c, t, h, fmi2True) == fmi2Error, "the error state accepted a step");
    EXPECT(f.Reset(c) == fmi2OK, "reset");
    EXPECT(f.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK, "setup after reset");

    EXPECT(f.FreeFMUstate(c, &state) == fmi2OK && state == NULL, "free state");
    EXPECT(f.FreeFMUstate(c, &copy) == fmi2OK && copy == NULL, "free copy");
    free(bytes);
    f.FreeInstance(c);
    dlclose(lib);
    /* the library pins itself (its solvers' worker threads may outlive a freed instance) */
    void *again = dlopen(path, RTLD_NOW | RTLD_NOLOAD);
    EXPECT(again != NULL, "the library was unloaded after dlclose");
    free(xml);
    if (failures) {
        fprintf(stderr, "fmu_master.c: %d failures\n", failures);
        return 1;
    }
    printf("fmu_master.c: all checks passed\n");
    return 0;
}
