// SPDX-License-Identifier: Apache-2.0
// acttok: compiler and instruction-set macros of the kernels (forced inlining, loops without aliasing, SIMD targets).
#pragma once

// Forces a function inline (GCC and Clang; elsewhere a plain `inline`): the kernels' bodies are compiled once per
// instruction set inside their per-ISA callers, which only works if they are inlined there.
#if defined(__GNUC__) || defined(__clang__)
#define ACTTOK_ALWAYS_INLINE [[gnu::always_inline]] inline
#else
#define ACTTOK_ALWAYS_INLINE inline
#endif

// Forces a lambda inline (after its parameter list; GCC and Clang, elsewhere nothing): helpers called from several
// places in a hot loop would otherwise reload their captured state from the stack on every call.
#if defined(__GNUC__) || defined(__clang__)
#define ACTTOK_INLINE_LAMBDA __attribute__((always_inline))
#else
#define ACTTOK_INLINE_LAMBDA
#endif

// Before a loop over buffers that never overlap: GCC ignores __restrict on local pointers in an inlined member
// function, and with more than ten run-time alias checks it would leave the loop scalar. (Clang's equivalent,
// vectorize(assume_safety), fails the build with -Wpass-failed where it cannot vectorize at -O2.)
#if defined(__GNUC__) && !defined(__clang__)
#define ACTTOK_NO_ALIAS _Pragma("GCC ivdep")
#else
#define ACTTOK_NO_ALIAS
#endif

// x86-64 with GCC or Clang: the kernels are compiled three times (baseline, AVX2+FMA, AVX-512F) and the widest one
// the CPU runs is picked at run time (core/detail/simd.hpp), so a default `-O3` build (SSE2 only) still gets the wide
// products. Define ACTTOK_NO_SIMD_DISPATCH to compile the baseline kernels only.
#if (defined(__GNUC__) || defined(__clang__)) && (defined(__x86_64__) || defined(__i386__)) && \
    !defined(ACTTOK_NO_SIMD_DISPATCH)
#define ACTTOK_SIMD_DISPATCH 1
// Attributes of the kernels compiled for one instruction set: [[ACTTOK_TARGET_AVX2]] void f();
#define ACTTOK_TARGET_AVX2 gnu::target("avx2,fma")
#define ACTTOK_TARGET_AVX512 gnu::target("avx512f,avx2,fma")
#else
#define ACTTOK_SIMD_DISPATCH 0
#endif

// SSE2 intrinsics (<emmintrin.h>) are available: every x86-64 target has them. Kernels written with them (the BPE
// scan) have a plain fallback elsewhere.
#if defined(__SSE2__) || defined(_M_X64)
#define ACTTOK_SSE2 1
#else
#define ACTTOK_SSE2 0
#endif

// Around code that must round every product before it is added, like SciPy's wheels (built without FMA
// contraction): GCC and Clang would otherwise contract a*b+c into one fused multiply-add where the target has FMA.
#if defined(__clang__)
#define ACTTOK_FP_CONTRACT_OFF_BEGIN _Pragma("float_control(push)") _Pragma("clang fp contract(off)")
#define ACTTOK_FP_CONTRACT_OFF_END _Pragma("float_control(pop)")
#elif defined(__GNUC__)
#define ACTTOK_FP_CONTRACT_OFF_BEGIN _Pragma("GCC push_options") _Pragma("GCC optimize(\"fp-contract=off\")")
#define ACTTOK_FP_CONTRACT_OFF_END _Pragma("GCC pop_options")
#else
#define ACTTOK_FP_CONTRACT_OFF_BEGIN
#define ACTTOK_FP_CONTRACT_OFF_END
#endif
