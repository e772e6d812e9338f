#pragma once

// MARVAL's instruction tokeniser: a SentencePiece model (libsentencepiece) trained on the
// instructions of the training worlds. The paper uses mT5's vocabulary, which is not available
// offline; navbridge trains its own, with the same special pieces T5 has: <pad> 0, </s> 1,
// <unk> 2, and one more, <mask> 3, for masked language modelling.
//
// libsentencepiece is reached through a small module of navbridge's (libnavbridge_spm.so, next
// to the libraries of the build) loaded privately: Debian's libsentencepiece embeds a protobuf
// that clashes with the libprotobuf libtorch loads (agent/marval/spm_shim.cpp). The module is
// looked for beside the program (../lib/), then in the build tree, then on the loader's path;
// NAVBRIDGE_SPM_MODULE names it explicitly.

#include <memory>
#include <string>
#include <vector>

namespace navbridge::agent::marval {

/// Whether SentencePiece can be loaded: false in AddressSanitizer builds, which refuse the
/// private loading the module needs (the tokenizer then throws InputError saying so).
bool tokenizerAvailable();

class Tokenizer {
 public:
  static constexpr int kPad = 0;
  static constexpr int kEos = 1;
  static constexpr int kUnk = 2;
  static constexpr int kMask = 3;

  /// Trains a unigram model of at most `vocab_size` pieces on `sentences` (the limit is soft:
  /// a small corpus gives fewer). Throws InputError for an empty corpus or a failed training.
  static Tokenizer train(const std::vector<std::string>& sentences, int vocab_size);
  /// Loads a model from its serialized form (serialized()); throws InputError naming `source`.
  static Tokenizer fromSerialized(const std::string& bytes, const std::string& source);

  Tokenizer(Tokenizer&&) noexcept;
  Tokenizer& operator=(Tokenizer&&) noexcept;
  ~Tokenizer();

  /// Token ids of `text`, lower-cased, ending with </s>, truncated to `max_tokens` (the last
  /// kept token is then </s>).
  std::vector<int> encode(const std::string& text, int max_tokens) const;
  int vocabSize() const;
  /// The model proto, for checkpoints.
  const std::string& serialized() const { return serialized_; }

 private:
  Tokenizer();
  struct Handle;
  std::unique_ptr<Handle> sp_;
  std::string serialized_;
};

}  // namespace navbridge::agent::marval
