/* The logger callback railcosim hands to every FMU (fmi2CallbackLogger). C because the callback
 * is variadic (printf-style) and Rust cannot define a variadic function on stable: this shim
 * formats the message with vsnprintf and passes the finished text to Rust
 * (railcosim_fmu_log_text in master/src/fmi.rs), which handles NULL pointers, any status value
 * and non-UTF-8 text. Nothing here dereferences a pointer the FMU passed except the format and
 * its arguments, as printf would. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

void railcosim_fmu_log_text(void *env, const char *instance_name, int status, const char *category,
                            const char *message);

void railcosim_fmu_logger(void *env, const char *instance_name, int status, const char *category,
                          const char *format, ...) {
    char small[1024];
    va_list args, again;
    int n;
    if (format == NULL) {
        railcosim_fmu_log_text(env, instance_name, status, category, NULL);
        return;
    }
    va_start(args, format);
    va_copy(again, args);
    n = vsnprintf(small, sizeof small, format, args);
    va_end(args);
    if (n < 0) {
        /* An encoding error in the format: pass the format itself, unformatted. */
        railcosim_fmu_log_text(env, instance_name, status, category, format);
    } else if ((size_t)n < sizeof small) {
        railcosim_fmu_log_text(env, instance_name, status, category, small);
    } else {
        char *big = malloc((size_t)n + 1);
        if (big != NULL) {
            vsnprintf(big, (size_t)n + 1, format, again);
            railcosim_fmu_log_text(env, instance_name, status, category, big);
            free(big);
        } else {
            railcosim_fmu_log_text(env, instance_name, status, category, small);
        }
    }
    va_end(again);
}
