/*
 * The FMI 2.0 logger callback is a C-variadic function
 * (fmi2CallbackLogger: env, instanceName, status, category, message, ...).
 * It formats the message with vsnprintf and hands the finished text to a
 * non-variadic sink in Rust through the component environment.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*crankcheck_log_sink)(void *data, const char *instance_name, int status,
                                    const char *category, const char *message);

/* Layout must match `LogEnvironment` in src/logger.rs. */
struct crankcheck_log_environment {
    crankcheck_log_sink sink;
    void *data;
};

void crankcheck_fmi2_logger(void *component_environment, const char *instance_name, int status,
                            const char *category, const char *message, ...) {
    struct crankcheck_log_environment *env = component_environment;
    char small[1024];
    char *text = small;
    char *heap = NULL;
    va_list args;
    int needed;

    if (env == NULL || env->sink == NULL) {
        return;
    }
    if (message == NULL) {
        env->sink(env->data, instance_name, status, category, "");
        return;
    }
    va_start(args, message);
    needed = vsnprintf(small, sizeof small, message, args);
    va_end(args);
    if (needed < 0) {
        /* Unformattable: pass the raw format string on. */
        text = (char *)message;
    } else if ((size_t)needed >= sizeof small) {
        heap = malloc((size_t)needed + 1);
        if (heap != NULL) {
            va_start(args, message);
            vsnprintf(heap, (size_t)needed + 1, message, args);
            va_end(args);
            text = heap;
        }
    }
    env->sink(env->data, instance_name, status, category, text);
    free(heap);
}
