#include "agent/marval/tokenizer.h"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <string>

#include "agent/marval/spm_shim.h"
#include "sim/core/error.h"

#ifndef NAVBRIDGE_SPM_MODULE_PATH
#define NAVBRIDGE_SPM_MODULE_PATH ""
#endif

namespace navbridge::agent::marval {
namespace {

std::string lower(const std::string& s) {
  std::string out = s;
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

constexpr int kDlopenFlags = RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND;

const SpmShim& spm() {
  static std::once_flag once;
  static SpmShim s;
  static std::string error;
  std::call_once(once, [] {
    if (!tokenizerAvailable()) {
      error =
          "SentencePiece is not available in sanitizer builds: AddressSanitizer refuses "
          "RTLD_DEEPBIND, and without it Debian's libsentencepiece (protobuf 3.14 inside) binds "
          "to the process's libprotobuf 3.21 and aborts";
      return;
    }
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("NAVBRIDGE_SPM_MODULE")) candidates.push_back(env);
    std::error_code ec;
    const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (!ec) candidates.push_back((exe.parent_path() / "../lib/libnavbridge_spm.so").string());
    if (*NAVBRIDGE_SPM_MODULE_PATH) candidates.push_back(NAVBRIDGE_SPM_MODULE_PATH);
    candidates.push_back("libnavbridge_spm.so");
    void* lib = nullptr;
    std::string tried;
    for (const auto& c : candidates) {
      if (c.find('/') != std::string::npos && !std::filesystem::exists(c)) continue;
      lib = dlopen(c.c_str(), kDlopenFlags);
      if (lib) break;
      tried += std::string(" ") + c + ": " + dlerror() + ";";
    }
    if (!lib) {
      error = "cannot load libnavbridge_spm.so (SentencePiece):" + tried;
      return;
    }
    try {
      s = bindSpmShim(lib);
    } catch (const InputError& e) {
      error = e.what();
    }
  });
  if (!error.empty()) throw InputError("tokenizer", "", error);
  return s;
}

std::string takeError(char* e) {
  std::string s = e ? e : "unknown error";
  if (e) spm().free_buffer(e);
  return s;
}

}  // namespace

bool tokenizerAvailable() {
#if defined(__SANITIZE_ADDRESS__)
  return false;
#else
  return true;
#endif
}

struct Tokenizer::Handle {
  void* sp = nullptr;
  ~Handle() {
    if (sp) spm().free_sp(sp);
  }
};

Tokenizer::Tokenizer() : sp_(std::make_unique<Handle>()) {}
Tokenizer::Tokenizer(Tokenizer&&) noexcept = default;
Tokenizer& Tokenizer::operator=(Tokenizer&&) noexcept = default;
Tokenizer::~Tokenizer() = default;

Tokenizer Tokenizer::train(const std::vector<std::string>& sentences, int vocab_size) {
  std::vector<std::string> text;
  for (const auto& s : sentences) {
    if (!s.empty()) text.push_back(lower(s));
  }
  if (text.empty()) throw InputError("tokenizer", "", "no instructions to train the tokenizer on");
  const std::vector<std::pair<std::string, std::string>> args = {
      {"model_type", "unigram"},
      {"vocab_size", std::to_string(vocab_size)},
      {"hard_vocab_limit", "false"},
      {"character_coverage", "1.0"},
      {"pad_id", "0"},
      {"eos_id", "1"},
      {"unk_id", "2"},
      {"bos_id", "-1"},
      {"user_defined_symbols", "<mask>"},
      {"num_threads", "1"},
      {"minloglevel", "2"},
      {"input_sentence_size", "0"},
      {"shuffle_input_sentence", "false"},
  };
  std::vector<const char*> ptrs, keys, values;
  for (const auto& s : text) ptrs.push_back(s.c_str());
  for (const auto& [k, v] : args) {
    keys.push_back(k.c_str());
    values.push_back(v.c_str());
  }
  char* model = nullptr;
  std::size_t size = 0;
  char* error = nullptr;
  if (spm().train(ptrs.data(), static_cast<int>(ptrs.size()), keys.data(), values.data(),
                  static_cast<int>(keys.size()), &model, &size, &error) != 0) {
    throw InputError("tokenizer", "", "SentencePiece training failed: " + takeError(error));
  }
  std::string bytes(model, size);
  spm().free_buffer(model);
  return fromSerialized(bytes, "tokenizer");
}

Tokenizer Tokenizer::fromSerialized(const std::string& bytes, const std::string& source) {
  Tokenizer t;
  t.serialized_ = bytes;
  char* error = nullptr;
  t.sp_->sp = spm().load(bytes.data(), bytes.size(), &error);
  if (!t.sp_->sp) {
    throw InputError(source, "tokenizer", "not a SentencePiece model: " + takeError(error));
  }
  if (spm().piece_to_id(t.sp_->sp, "<mask>") != kMask || spm().info(t.sp_->sp, 1) != kPad ||
      spm().info(t.sp_->sp, 2) != kEos) {
    throw InputError(source, "tokenizer", "the SentencePiece model lacks MARVAL's special pieces");
  }
  return t;
}

std::vector<int> Tokenizer::encode(const std::string& text, int max_tokens) const {
  const std::string l = lower(text);
  std::vector<int> ids(64);
  int n = spm().encode(sp_->sp, l.c_str(), ids.data(), static_cast<int>(ids.size()));
  if (n > static_cast<int>(ids.size())) {
    ids.resize(static_cast<std::size_t>(n));
    n = spm().encode(sp_->sp, l.c_str(), ids.data(), n);
  }
  ids.resize(static_cast<std::size_t>(n));
  if (max_tokens > 0 && static_cast<int>(ids.size()) >= max_tokens) {
    ids.resize(static_cast<std::size_t>(std::max(0, max_tokens - 1)));
  }
  ids.push_back(kEos);
  return ids;
}

int Tokenizer::vocabSize() const { return spm().info(sp_->sp, 0); }

namespace {

template <typename F>
void bindFunction(void* lib, const char* name, F& f) {
  f = reinterpret_cast<F>(dlsym(lib, name));
  if (!f) throw InputError("libnavbridge_spm.so", name, "missing function");
}

}  // namespace

SpmShim bindSpmShim(void* lib) {
  SpmShim s;
  bindFunction(lib, "nb_spm_train", s.train);
  bindFunction(lib, "nb_spm_load", s.load);
  bindFunction(lib, "nb_spm_encode", s.encode);
  bindFunction(lib, "nb_spm_piece_to_id", s.piece_to_id);
  bindFunction(lib, "nb_spm_info", s.info);
  bindFunction(lib, "nb_spm_free", s.free_sp);
  bindFunction(lib, "nb_spm_free_buffer", s.free_buffer);
  return s;
}

}  // namespace navbridge::agent::marval
