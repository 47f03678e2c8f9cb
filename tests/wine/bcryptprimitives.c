/*
 * A stand-in for Windows' bcryptprimitives.dll, for the Wine tests only (never shipped).
 *
 * Rust's standard library imports ProcessPrng from bcryptprimitives.dll (Windows 10 and
 * later); Wine 8 has no such DLL, so no Rust program or DLL would load. This one exports
 * ProcessPrng and fills the buffer from RtlGenRandom (advapi32's SystemFunction036).
 *
 *   x86_64-w64-mingw32-gcc -shared -o bcryptprimitives.dll bcryptprimitives.c -ladvapi32
 */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG chunk = length > 0x10000000u ? 0x10000000u : (ULONG)length;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
