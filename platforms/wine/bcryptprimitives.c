/* bcryptprimitives.dll for Wine 8.0, which lacks it: Rust's standard library for Windows
   imports ProcessPrng from it (to seed HashMap's hasher) and a program that uses one does not
   start without it. This one fills the buffer from RtlGenRandom (advapi32), which Wine has.
   Only scripts/abuse-wine uses it, for the abuse harness under Wine; the FMU libraries import
   nothing from bcryptprimitives.dll (tests/python/test_platforms.py). */
#include <windows.h>
#include <ntsecapi.h>

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG chunk = length > 0x40000000 ? 0x40000000 : (ULONG)length;
        if (!RtlGenRandom(data, chunk)) return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
