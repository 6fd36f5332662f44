/* Shared by the FMI 3.0 wrapper files (fmi3Functions.c, fmi3Unsupported.c). */
#ifndef IMPACTSIM_FMI3_WRAPPER_H
#define IMPACTSIM_FMI3_WRAPPER_H

#include "fmi3Functions.h"

/* the FMI 3 functions name their first argument `instance` */
#define INST ((Instance *)instance)
#define CHECK(c)                      \
    do {                              \
        if (!(c)) return fmi3Error;   \
    } while (0)

/* logs "<what> is not supported" and returns fmi3Error */
fmi3Status fmi3_unsupported(fmi3Instance instance, const char *what);

#endif
