#pragma once
/// \file
/// \brief Compiler hints used by the evaluation code.

/// \brief Marks a function whose callees are all to be inlined into it (GCC, Clang), so that the
///        constant evaluation flags it passes down fold the constraints' branches away.
/// \def MBKIN_NOINLINE
/// \brief Keeps a function out of line: a cold path (building an error message), or a kernel that
///        many call sites share (System's evaluation kernels, which must stay small enough for the
///        instruction cache).
#if defined(__GNUC__) || defined(__clang__)
#define MBKIN_FLATTEN __attribute__((flatten))
#define MBKIN_NOINLINE __attribute__((noinline))
#else
#define MBKIN_FLATTEN
#define MBKIN_NOINLINE
#endif
