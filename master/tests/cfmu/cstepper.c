/* Test scaffolding: a plain-C FMI 2.0 Co-Simulation FMU (not built with this project's export
 * layer), so the master is tested against an FMU written the way other tools write them.
 * Model: dx/dt = -k x + u, solved exactly over each step with u held; y = u (direct
 * feedthrough); steps counts doSteps; mode 2 (hold) or enabled = false freezes x; a doStep whose
 * end reaches fail_at (>= 0) returns fmi2Error after logging why; z = u / 2 + 1 (direct feedthrough,
 * for the Initialization Mode loop test); setting k <= 0 returns fmi2Warning (the value is kept);
 * wagon[7].axle[1].right.YQ = x (1 - x) and the calculated parameters bodies = 3, dofs = 7 feed
 * the run summary, as do wagon[7].axle[1].curvature = u - 0.5, .left.YQ2m = x (1 - x) and
 * .right.YQ2m = u (the railway summary's curve windows and outer wheels). end_at (>= 0) ends
 * the simulation there: the doStep reaching it advances x to end_at and returns fmi2Discard with fmi2Terminated true and fmi2LastSuccessfulTime = end_at;
 * discard_at (>= 0) returns fmi2Discard without ending (fmi2Terminated false); fail_at = 0 makes
 * fmi2EnterInitializationMode fail; odd_logs = 1 makes fmi2EnterInitializationMode log with NULL
 * pointers, out-of-range statuses, a non-UTF-8 message and printf arguments. fmi2Terminate in
 * Initialization Mode is refused (fmi2Error, logged "fmi2Terminate in Initialization Mode") as the
 * Reference FMUs refuse it. rate = k is a tunable calculated parameter (not settable).
 * setup.tolerance and setup.stop report what fmi2SetupExperiment received (-1: not defined).
 * Compile with -DOMIT_DOSTEP to leave out fmi2DoStep and fmi2CancelStep (missing-symbol test). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

#define GUID "{c5e1a7d2-0000-4000-8000-cstepper0001}"

typedef struct {
    fmi2CallbackFunctions cb;
    char name[64];
    double k, x0, u, x, fail_at, time, end_at, discard_at, setup_tol, setup_stop;
    int steps, mode, enabled, initialized, entered, ended, odd_logs;
    char label[64];
} M;

static void say(M *m, fmi2Status s, const char *cat, const char *msg, double v) {
    if (m->cb.logger) m->cb.logger(m->cb.componentEnvironment, m->name, s, cat, msg, v);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) { return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *f, fmi2Boolean visible, fmi2Boolean logging) {
    if (type != fmi2CoSimulation) return NULL;
    if (strcmp(guid, GUID) != 0) {
        if (f && f->logger) f->logger(f->componentEnvironment, name, fmi2Error, "logStatusError",
                                      "wrong GUID %s, expected %s", guid, GUID);
        return NULL;
    }
    if (res == NULL || strncmp(res, "file:", 5) != 0) {
        if (f && f->logger) f->logger(f->componentEnvironment, name, fmi2Error, "logStatusError",
                                      "resource location %s is not a file: URI", res ? res : "(null)");
        return NULL;
    }
    M *m = (M *)f->allocateMemory(1, sizeof(M));
    m->cb = *f;
    strncpy(m->name, name, sizeof m->name - 1);
    m->k = 1.0; m->x0 = 1.0; m->u = 0.0; m->x = 1.0; m->fail_at = -1.0;
    m->end_at = -1.0; m->discard_at = -1.0;
    m->mode = 1; m->enabled = 1; strcpy(m->label, "cstepper");
    return m;
}
void fmi2FreeInstance(fmi2Component c) { M *m = c; m->cb.freeMemory(m); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real t1) {
    M *m = c;
    m->time = t0;
    m->setup_tol = td ? tol : -1.0;
    m->setup_stop = sd ? t1 : -1.0;
    return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    M *m = c;
    if (m->fail_at == 0) {
        say(m, fmi2Error, "logStatusError", "fail_at = %g: failing in fmi2EnterInitializationMode", 0.0);
        return fmi2Error;
    }
    if (m->odd_logs && m->cb.logger) {
        fmi2CallbackLogger log = m->cb.logger;
        void *env = m->cb.componentEnvironment;
        log(env, NULL, fmi2OK, "logEvents", "odd 1: NULL instance name");
        log(env, m->name, fmi2OK, NULL, "odd 2: NULL category");
        log(env, m->name, fmi2OK, "logEvents", NULL);
        log(env, m->name, fmi2Pending, "logEvents", "odd 4: status fmi2Pending");
        log(env, m->name, (fmi2Status)42, "logEvents", "odd 5: status 42");
        log(env, m->name, fmi2Warning, "logEvents", "odd 6: caf\xe9 \xff (Latin-1 bytes)");
        log(env, m->name, fmi2OK, "logEvents", "odd 7: %d %s %.3f", 42, "args", 3.14159);
    }
    m->x = m->x0;
    m->entered = 1;
    return fmi2OK;
}
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { ((M *)c)->initialized = 1; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) {
    M *m = c;
    if (m->entered && !m->initialized) {
        say(m, fmi2Error, "logStatusError", "fmi2Terminate in Initialization Mode (FMI 2.0 forbids it)", 0.0);
        return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2Reset(fmi2Component c) { return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    M *m = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case 1: v[i] = m->k; break;
        case 2: v[i] = m->x0; break;
        case 3: v[i] = m->u; break;
        case 4: v[i] = m->x; break;
        case 5: v[i] = m->u; break;
        case 6: v[i] = m->fail_at; break;
        case 13: v[i] = m->time; break;
        case 15: v[i] = m->u / 2 + 1; break;
        case 16: v[i] = m->x * (1 - m->x); break;
        case 25: v[i] = m->u - 0.5; break;
        case 26: v[i] = m->x * (1 - m->x); break;
        case 27: v[i] = m->u; break;
        case 19: v[i] = m->end_at; break;
        case 20: v[i] = m->discard_at; break;
        case 22: v[i] = m->k; break;
        case 23: v[i] = m->setup_tol; break;
        case 24: v[i] = m->setup_stop; break;
        default: say(m, fmi2Error, "logStatusError", "no Real with value reference %g", vr[i]); return fmi2Error;
        }
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    M *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 8) v[i] = m->steps;
        else if (vr[i] == 9) v[i] = m->mode;
        else if (vr[i] == 17) v[i] = 3;
        else if (vr[i] == 18) v[i] = 7;
        else if (vr[i] == 21) v[i] = m->odd_logs;
        else return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    M *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 11) v[i] = m->enabled;
        else if (vr[i] == 14) v[i] = m->x > 0;
        else return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    M *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 10) v[i] = m->label; else return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    M *m = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case 1:
            m->k = v[i];
            if (v[i] <= 0) { say(m, fmi2Warning, "logStatusWarning", "k = %g <= 0: x grows", v[i]); return fmi2Warning; }
            break;
        case 2: m->x0 = v[i]; break;
        case 3: m->u = v[i]; break;
        case 6: m->fail_at = v[i]; break;
        case 19: m->end_at = v[i]; break;
        case 20: m->discard_at = v[i]; break;
        default: say(m, fmi2Error, "logStatusError", "Real %g cannot be set", vr[i]); return fmi2Error;
        }
    }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    M *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 9 && (v[i] == 1 || v[i] == 2)) m->mode = v[i];
        else if (vr[i] == 21) m->odd_logs = v[i];
        else { say(m, fmi2Error, "logStatusError", "bad Integer value %g", v[i]); return fmi2Error; }
    }
    return fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    M *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 11) m->enabled = v[i] != 0; else return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    M *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 10) { strncpy(m->label, v[i], sizeof m->label - 1); } else return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { return fmi2Error; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference a[], size_t na,
                                        const fmi2ValueReference b[], size_t nb, const fmi2Real dv[], fmi2Real du[]) { return fmi2Error; }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) { return fmi2Error; }
#ifndef OMIT_DOSTEP
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSet) {
    M *m = c;
    if (m->fail_at >= 0 && t + h >= m->fail_at) {
        say(m, fmi2Error, "logStatusError", "fail_at reached at t = %g", t + h);
        return fmi2Error;
    }
    if (m->discard_at >= 0 && t + h >= m->discard_at) {
        say(m, fmi2Warning, "logStatusWarning", "discard_at reached at t = %g", t + h);
        return fmi2Discard;
    }
    int ends = m->end_at >= 0 && t + h >= m->end_at;
    double reached = ends ? m->end_at : t + h;
    if (m->mode == 1 && m->enabled) {
        double e = m->u / m->k;
        m->x = e + (m->x - e) * exp(-m->k * (reached - t));
    }
    m->steps += 1;
    m->time = reached;
    if (ends) {
        m->ended = 1;
        say(m, fmi2Discard, "logStatusWarning", "end_at = %g reached: the simulation ends", m->end_at);
        return fmi2Discard;
    }
    return fmi2OK;
}
fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
#endif
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { return fmi2Error; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = ((M *)c)->time;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { return fmi2Error; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    if (s != fmi2Terminated) return fmi2Discard;
    *v = ((M *)c)->ended;
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { return fmi2Error; }
