/* fmi3_glue_state.c: FMU states of an FMI 3.0 instance, over the FMI 2.0 glue's store and
 * blob (fmi2_glue_state.c, docs/fmu-state.md).
 *
 * Serialized FMI 3.0 state: a header of FMI3_BLOB_HEADER bytes, then the FMI 2.0 blob of
 * the same model, which carries the checksum and every content check:
 *       0  8 bytes  magic "ASPIFMI3"
 *       8  u32      FMI 3.0 layer version (FMI3_BLOB_VERSION), little-endian
 *      12  u32      0
 *      16           the FMI 2.0 blob ("ASPIFMUS" ...)
 * The header tells the two apart: an FMI 2.0 state (of fmi2SerializeFMUstate) is refused
 * by fmi3DeserializeFMUState with a message saying so, and an FMI 3.0 state by
 * fmi2DeSerializeFMUstate (its magic is not the FMI 2.0 blob's). */
#include <string.h>

#include "fmi3_glue.h"

static const unsigned char FMI3_BLOB_MAGIC[8] = {'A', 'S', 'P', 'I', 'F', 'M', 'I', '3'};
static const unsigned char FMI2_BLOB_MAGIC[8] = {'A', 'S', 'P', 'I', 'F', 'M', 'U', 'S'};
#define FMI3_BLOB_VERSION 1u
#define FMI3_BLOB_HEADER 16u

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    ENTER3;
    return (fmi3Status)fmi2GetFMUstate(w->inner, (fmi2FMUstate *)FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    ENTER3;
    return (fmi3Status)fmi2SetFMUstate(w->inner, (fmi2FMUstate)FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    ENTER3;
    return (fmi3Status)fmi2FreeFMUstate(w->inner, (fmi2FMUstate *)FMUState);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    fmi2Status s;
    ENTER3;
    s = fmi2SerializedFMUstateSize(w->inner, (fmi2FMUstate)FMUState, size);
    if (s <= fmi2Warning && size) *size += FMI3_BLOB_HEADER;
    return (fmi3Status)s;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size)
{
    unsigned char header[FMI3_BLOB_HEADER] = {0};
    fmi2Status s;
    ENTER3;
    if (!serializedState || size < FMI3_BLOB_HEADER)
        return (fmi3Status)glue_fail(w->inner, __func__, "size = %zu is smaller than fmi3SerializedFMUStateSize "
                                     "says (or serializedState is NULL)", size);
    s = fmi2SerializeFMUstate(w->inner, (fmi2FMUstate)FMUState, (fmi2Byte *)serializedState + FMI3_BLOB_HEADER,
                              size - FMI3_BLOB_HEADER);
    if (s <= fmi2Warning) {
        memcpy(header, FMI3_BLOB_MAGIC, sizeof FMI3_BLOB_MAGIC);
        header[8] = (unsigned char)FMI3_BLOB_VERSION;  /* u32 little-endian, < 256 */
        memcpy(serializedState, header, sizeof header);
    }
    return (fmi3Status)s;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    const unsigned char *b = serializedState;
    ENTER3;
    if (b && size >= sizeof FMI2_BLOB_MAGIC && memcmp(b, FMI2_BLOB_MAGIC, sizeof FMI2_BLOB_MAGIC) == 0)
        return (fmi3Status)glue_fail(w->inner, __func__, "this is a serialized FMI 2.0 state (of "
                                     "fmi2SerializeFMUstate): an FMI 3.0 instance loads only states of "
                                     "fmi3SerializeFMUState");
    if (!b || size < FMI3_BLOB_HEADER || memcmp(b, FMI3_BLOB_MAGIC, sizeof FMI3_BLOB_MAGIC) != 0)
        return (fmi3Status)glue_fail(w->inner, __func__, "not a serialized state of this FMU (no \"ASPIFMI3\" "
                                     "header in its %zu bytes)", b ? size : 0);
    if (b[8] != FMI3_BLOB_VERSION || b[9] || b[10] || b[11] || b[12] || b[13] || b[14] || b[15])
        return (fmi3Status)glue_fail(w->inner, __func__, "FMI 3.0 state layer version %u, this FMU reads %u",
                                     (unsigned)b[8] | (unsigned)b[9] << 8, FMI3_BLOB_VERSION);
    return (fmi3Status)fmi2DeSerializeFMUstate(w->inner, (const fmi2Byte *)b + FMI3_BLOB_HEADER, size - FMI3_BLOB_HEADER,
                                               (fmi2FMUstate *)FMUState);
}
