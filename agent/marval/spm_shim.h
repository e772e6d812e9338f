#pragma once

// The C interface of libnavbridge_spm.so (agent/marval/spm_shim.cpp), SentencePiece behind a
// module loaded with dlopen(RTLD_LOCAL | RTLD_DEEPBIND) so that its protobuf stays private.
// Functions that fail return nonzero (or null) and hand back a message to free with free_buffer.

#include <cstddef>

namespace navbridge::agent::marval {

/// The module's functions, bound by bindSpmShim.
struct SpmShim {
  /// Trains on `n` sentences with `n_args` key=value options; the model bytes into model/size.
  int (*train)(const char* const* sentences, int n, const char* const* keys,
               const char* const* values, int n_args, char** model, std::size_t* size,
               char** error) = nullptr;
  /// Loads a serialized model; null and `error` on failure.
  void* (*load)(const char* model, std::size_t size, char** error) = nullptr;
  /// The ids of `text` into `ids` (at most `capacity`); returns the full count.
  int (*encode)(void* sp, const char* text, int* ids, int capacity) = nullptr;
  int (*piece_to_id)(void* sp, const char* piece) = nullptr;
  /// 0: vocabulary size, 1: pad id, 2: eos id, other: unk id.
  int (*info)(void* sp, int what) = nullptr;
  void (*free_sp)(void* sp) = nullptr;
  void (*free_buffer)(char* buffer) = nullptr;
};

/// The functions of the module `lib` (a dlopen handle); InputError naming a missing one.
SpmShim bindSpmShim(void* lib);

}  // namespace navbridge::agent::marval
