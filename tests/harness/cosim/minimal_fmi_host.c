/* A minimal FMI 2.0 co-simulation host, for tests/harness/cosim/test_win64.py.
 *
 * It loads an FMU's binary (LoadLibrary/GetProcAddress on Windows, dlopen/dlsym elsewhere), sets
 * Real parameters, steps with integer time t_k = k h, applies piecewise-constant Real inputs from a
 * file and prints the bits of the Real outputs after every step, one line per step, as hexadecimal
 * 64-bit words: the same source compiled with gcc (linux64) and mingw (win64, run under wine) must
 * print the same lines.
 *
 *   minimal_fmi_host BINARY GUID STEPS H_BITS SCHEDULE OUTPUT_VR...
 *
 * H_BITS is the step size as a 16-digit hex IEEE-754 word.  SCHEDULE is a text file with lines
 * "k vr bits": before step k (k = -1: in initialization mode, for parameters) set Real vr to the
 * double with those bits.  Exit 1 with a message on any status other than fmi2OK.
 */
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifdef _WIN32
#include <windows.h>
typedef HMODULE library;
static library open_library(const char *path) { return LoadLibraryA(path); }
static void *symbol(library lib, const char *name) { return (void *)GetProcAddress(lib, name); }
#else
#include <dlfcn.h>
typedef void *library;
static library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(library lib, const char *name) { return dlsym(lib, name); }
#endif

#define MAX_ROWS 100000
#define MAX_OUTPUTS 64

typedef struct { long k; fmi2ValueReference vr; fmi2Real value; } schedule_row;

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    va_list args;
    (void)env;
    va_start(args, message);
    fprintf(stderr, "[%s %d %s] ", instance ? instance : "?", (int)status, category ? category : "");
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static double from_bits(const char *text) {
    uint64_t u = strtoull(text, NULL, 16);
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

static uint64_t to_bits(double d) {
    uint64_t u;
    memcpy(&u, &d, sizeof u);
    return u;
}

static void *need(library lib, const char *name) {
    void *f = symbol(lib, name);
    if (!f) {
        fprintf(stderr, "the binary has no %s\n", name);
        exit(1);
    }
    return f;
}

#define CHECK(call, what) do { if ((call) != fmi2OK) { fprintf(stderr, "%s failed\n", what); return 1; } } while (0)

int main(int argc, char **argv) {
    static schedule_row rows[MAX_ROWS];
    fmi2ValueReference out_vr[MAX_OUTPUTS];
    fmi2Real out[MAX_OUTPUTS];
    size_t n_rows = 0, next = 0, n_out, i;
    long steps, k;
    double h;
    char k_text[64], vr_text[64], bits_text[64];
    FILE *f;
    library lib;
    fmi2Component c;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

    if (argc < 7 || argc - 6 > MAX_OUTPUTS) {
        fprintf(stderr, "usage: %s BINARY GUID STEPS H_BITS SCHEDULE OUTPUT_VR...\n", argv[0]);
        return 2;
    }
    steps = strtol(argv[3], NULL, 10);
    h = from_bits(argv[4]);
    n_out = (size_t)(argc - 6);
    for (i = 0; i < n_out; ++i) out_vr[i] = (fmi2ValueReference)strtoul(argv[6 + i], NULL, 10);
    if (!(f = fopen(argv[5], "r"))) {
        fprintf(stderr, "cannot open %s\n", argv[5]);
        return 1;
    }
    while (n_rows < MAX_ROWS && fscanf(f, "%63s %63s %63s", k_text, vr_text, bits_text) == 3) {
        rows[n_rows].k = strtol(k_text, NULL, 10);
        rows[n_rows].vr = (fmi2ValueReference)strtoul(vr_text, NULL, 10);
        rows[n_rows].value = from_bits(bits_text);
        ++n_rows;
    }
    fclose(f);
    if (!(lib = open_library(argv[1]))) {
        fprintf(stderr, "cannot load %s\n", argv[1]);
        return 1;
    }
    {
        fmi2InstantiateTYPE *instantiate = (fmi2InstantiateTYPE *)need(lib, "fmi2Instantiate");
        fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)need(lib, "fmi2SetupExperiment");
        fmi2EnterInitializationModeTYPE *enter = (fmi2EnterInitializationModeTYPE *)need(lib, "fmi2EnterInitializationMode");
        fmi2ExitInitializationModeTYPE *exit_init = (fmi2ExitInitializationModeTYPE *)need(lib, "fmi2ExitInitializationMode");
        fmi2SetRealTYPE *set_real = (fmi2SetRealTYPE *)need(lib, "fmi2SetReal");
        fmi2GetRealTYPE *get_real = (fmi2GetRealTYPE *)need(lib, "fmi2GetReal");
        fmi2DoStepTYPE *do_step = (fmi2DoStepTYPE *)need(lib, "fmi2DoStep");
        fmi2TerminateTYPE *terminate = (fmi2TerminateTYPE *)need(lib, "fmi2Terminate");
        fmi2FreeInstanceTYPE *free_instance = (fmi2FreeInstanceTYPE *)need(lib, "fmi2FreeInstance");

        c = instantiate("host", fmi2CoSimulation, argv[2], "file:///resources", &callbacks, fmi2False, fmi2False);
        if (!c) {
            fprintf(stderr, "fmi2Instantiate failed\n");
            return 1;
        }
        CHECK(setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
        CHECK(enter(c), "fmi2EnterInitializationMode");
        for (; next < n_rows && rows[next].k < 0; ++next)
            CHECK(set_real(c, &rows[next].vr, 1, &rows[next].value), "fmi2SetReal (parameter)");
        CHECK(exit_init(c), "fmi2ExitInitializationMode");
        for (k = 0; k < steps; ++k) {
            for (; next < n_rows && rows[next].k <= k; ++next)
                CHECK(set_real(c, &rows[next].vr, 1, &rows[next].value), "fmi2SetReal (input)");
            CHECK(do_step(c, (double)k * h, h, fmi2True), "fmi2DoStep");
            CHECK(get_real(c, out_vr, n_out, out), "fmi2GetReal");
            for (i = 0; i < n_out; ++i) printf(i ? " %016" PRIx64 : "%016" PRIx64, to_bits(out[i]));
            printf("\n");
        }
        CHECK(terminate(c), "fmi2Terminate");
        free_instance(c);
    }
    return 0;
}
