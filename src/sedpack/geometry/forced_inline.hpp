// The engine's forced inlining, as two macros. In the optimised builds they are GCC's
// SEDPACK_ALWAYS_INLINE (a small hot function, inlined into the large loops where the compiler's
// heuristics would leave a call) and SEDPACK_FLATTEN (every call inside the function inlined,
// recursively). Inlining changes no result: the build keeps IEEE semantics
// (-ffp-contract=off), so the same operations in the same order give the same bits.
//
// The sanitizer build (CMake option SEDPACK_SANITIZE, which defines SEDPACK_NO_FORCED_INLINE)
// checks memory and undefined behaviour, not speed: there both macros are empty, because the
// instrumented code of a flattened step made one translation unit (engine/run.cpp, every
// engine instantiation) take tens of minutes to compile at -O1.
#pragma once

#ifdef SEDPACK_NO_FORCED_INLINE
#define SEDPACK_ALWAYS_INLINE
#define SEDPACK_FLATTEN
#else
#define SEDPACK_ALWAYS_INLINE [[gnu::always_inline]]
#define SEDPACK_FLATTEN [[gnu::flatten]]
#endif
