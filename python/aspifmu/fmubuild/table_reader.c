/* table_reader.c: compiled with a model's sources into a library that hands the model's
 * variable table to the build (aspifmu.fmubuild.table, through ctypes). It is never put
 * into an FMU, whose binary exports the fmi2 functions only. The reader checks the ABI
 * version and the struct sizes before it trusts its mirror of model.h's layout. */
#include "model.h"

#if defined(_WIN32) || defined(__CYGWIN__)
#define TABLE_READER_EXPORT __declspec(dllexport)
#else
#define TABLE_READER_EXPORT __attribute__((visibility("default")))
#endif

TABLE_READER_EXPORT unsigned int aspifmu_table_abi_version(void)
{
    return ASPIFMU_MODEL_ABI_VERSION;
}

/* which = 0: sizeof(ModelVariable), 1: sizeof(ModelInterface) */
TABLE_READER_EXPORT size_t aspifmu_table_struct_size(int which)
{
    return which == 0 ? sizeof(ModelVariable) : sizeof(ModelInterface);
}

TABLE_READER_EXPORT const ModelInterface *aspifmu_table(void)
{
    return aspifmu_model();
}
