/* The importer's fmi2CallbackLogger: formats the (printf-style) message with vsnprintf
   and hands (environment, instance name, status, category, message) to Rust. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

extern void fmu_host_fmi2_log_sink(void *env, const char *instance_name, int status,
                                 const char *category, const char *message);

void fmu_host_fmi2_logger(void *env, const char *instance_name, int status,
                        const char *category, const char *fmt, ...) {
  char stack[1024];
  char *buf = stack;
  va_list ap;
  if (fmt == NULL) {
    fmu_host_fmi2_log_sink(env, instance_name, status, category, "(null format)");
    return;
  }
  va_start(ap, fmt);
  int len = vsnprintf(stack, sizeof stack, fmt, ap);
  va_end(ap);
  if (len < 0) {
    fmu_host_fmi2_log_sink(env, instance_name, status, category, "(vsnprintf failed)");
    return;
  }
  if ((size_t)len >= sizeof stack) {
    buf = malloc((size_t)len + 1);
    if (buf == NULL) {
      fmu_host_fmi2_log_sink(env, instance_name, status, category, stack);
      return;
    }
    va_start(ap, fmt);
    vsnprintf(buf, (size_t)len + 1, fmt, ap);
    va_end(ap);
  }
  fmu_host_fmi2_log_sink(env, instance_name, status, category, buf);
  if (buf != stack) free(buf);
}
