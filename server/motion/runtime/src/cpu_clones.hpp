#pragma once
// The hottest evaluation loops are compiled twice, for x86-64-v3 (AVX2 + FMA) and for baseline
// x86-64, and the loader picks the one this CPU runs (GCC target_clones, an ifunc). The v3 form
// fuses multiply-adds, so its results may differ from the baseline's in the last bit; every
// caller on one machine gets the same form. Elsewhere (clang, other architectures) it is empty.

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define MOCAP_CPU_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define MOCAP_CPU_CLONES
#endif
