/* FMI 3.0 functions for what the compiled models never have: variables of types other than
 * Float64, Int32 and Boolean, binaries, clocks, variable dependencies at run time (they are in
 * modelDescription.xml), configuration mode and Scheduled Execution. Empty calls succeed; all
 * others fail with a logged reason. */
#include <stddef.h>

#include "fmi3Functions.h"
#include "fmi3_wrapper.h"
#include "instance.h"

/* the model has no variables of the remaining types: only empty calls succeed */
#define NO_VARIABLES(fn, T, CONST)                                                          \
    fmi3Status fn(fmi3Instance instance, const fmi3ValueReference valueReferences[],        \
                  size_t nValueReferences, CONST T values[], size_t nValues)                \
    {                                                                                       \
        (void)valueReferences;                                                              \
        (void)values;                                                                       \
        (void)nValues;                                                                      \
        CHECK(instance);                                                                    \
        return nValueReferences == 0 ? fmi3OK : fmi3_unsupported(instance, #fn " (no such variables)"); \
    }
#define NOTHING
NO_VARIABLES(fmi3GetFloat32, fmi3Float32, NOTHING)
NO_VARIABLES(fmi3GetInt8, fmi3Int8, NOTHING)
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8, NOTHING)
NO_VARIABLES(fmi3GetInt16, fmi3Int16, NOTHING)
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16, NOTHING)
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32, NOTHING)
NO_VARIABLES(fmi3GetInt64, fmi3Int64, NOTHING)
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64, NOTHING)
NO_VARIABLES(fmi3GetString, fmi3String, NOTHING)
NO_VARIABLES(fmi3SetFloat32, fmi3Float32, const)
NO_VARIABLES(fmi3SetInt8, fmi3Int8, const)
NO_VARIABLES(fmi3SetUInt8, fmi3UInt8, const)
NO_VARIABLES(fmi3SetInt16, fmi3Int16, const)
NO_VARIABLES(fmi3SetUInt16, fmi3UInt16, const)
NO_VARIABLES(fmi3SetUInt32, fmi3UInt32, const)
NO_VARIABLES(fmi3SetInt64, fmi3Int64, const)
NO_VARIABLES(fmi3SetUInt64, fmi3UInt64, const)
NO_VARIABLES(fmi3SetString, fmi3String, const)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues)
{
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    CHECK(instance);
    return nValueReferences == 0 ? fmi3OK : fmi3_unsupported(instance, "fmi3GetBinary");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    CHECK(instance);
    return nValueReferences == 0 ? fmi3OK : fmi3_unsupported(instance, "fmi3SetBinary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[])
{
    (void)valueReferences;
    (void)values;
    CHECK(instance);
    return nValueReferences == 0 ? fmi3OK : fmi3_unsupported(instance, "fmi3GetClock");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[])
{
    (void)valueReferences;
    (void)values;
    CHECK(instance);
    return nValueReferences == 0 ? fmi3OK : fmi3_unsupported(instance, "fmi3SetClock");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference;
    (void)nDependencies;
    return fmi3_unsupported(instance, "fmi3GetNumberOfVariableDependencies");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies)
{
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    return fmi3_unsupported(instance, "fmi3GetVariableDependencies");
}

/* ---- configuration, clocks, scheduled execution: not supported --------------------------- */

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return fmi3_unsupported(instance, "fmi3EnterConfigurationMode");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return fmi3_unsupported(instance, "fmi3ExitConfigurationMode");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    (void)vr, (void)n, (void)intervals, (void)qualifiers;
    return fmi3_unsupported(instance, "fmi3GetIntervalDecimal");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[])
{
    (void)vr, (void)n, (void)counters, (void)resolutions, (void)qualifiers;
    return fmi3_unsupported(instance, "fmi3GetIntervalFraction");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                               fmi3Float64 shifts[])
{
    (void)vr, (void)n, (void)shifts;
    return fmi3_unsupported(instance, "fmi3GetShiftDecimal");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)vr, (void)n, (void)counters, (void)resolutions;
    return fmi3_unsupported(instance, "fmi3GetShiftFraction");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                  const fmi3Float64 intervals[])
{
    (void)vr, (void)n, (void)intervals;
    return fmi3_unsupported(instance, "fmi3SetIntervalDecimal");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr, (void)n, (void)counters, (void)resolutions;
    return fmi3_unsupported(instance, "fmi3SetIntervalFraction");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                               const fmi3Float64 shifts[])
{
    (void)vr, (void)n, (void)shifts;
    return fmi3_unsupported(instance, "fmi3SetShiftDecimal");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)vr, (void)n, (void)counters, (void)resolutions;
    return fmi3_unsupported(instance, "fmi3SetShiftFraction");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference, (void)activationTime;
    return fmi3_unsupported(instance, "Scheduled Execution");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    CHECK(instance);
    return fmi3OK; /* no clocked partitions: nothing to evaluate */
}
