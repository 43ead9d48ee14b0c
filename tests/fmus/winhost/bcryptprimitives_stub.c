/* Test scaffolding for wine only: Rust's Windows standard library (1.78 and later) draws its
 * random seeds from bcryptprimitives.dll!ProcessPrng, which every Windows 10/11 ships but wine
 * 8.0 (Debian 12) lacks. This stand-in, placed beside winhost.exe, implements ProcessPrng with
 * advapi32's RtlGenRandom so that the FMU's DLL loads under wine; it is never packed into an FMU.
 * Build: x86_64-w64-mingw32-gcc -shared -o bcryptprimitives.dll bcryptprimitives_stub.c */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length); /* RtlGenRandom */

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG chunk = length > 0x10000000 ? 0x10000000 : (ULONG)length;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
