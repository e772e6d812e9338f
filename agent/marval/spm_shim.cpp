// A C interface to libsentencepiece, built as its own module (libnavbridge_spm.so) that the
// tokenizer loads with dlopen(RTLD_LOCAL | RTLD_DEEPBIND). Debian's libsentencepiece carries
// its own copy of protobuf-lite and exports its symbols; linked into a process that also loads
// libprotobuf (libtorch and OpenCV's DNN module do), the two copies bind to each other and the
// process crashes before main. Loaded this way, sentencepiece and its protobuf stay private.

#include <sentencepiece_processor.h>
#include <sentencepiece_trainer.h>

#include <cstdlib>
#include <cstring>
#include <string>
#include <unordered_map>
#include <vector>

namespace {

char* copyOut(const std::string& s) {
  char* p = static_cast<char*>(std::malloc(s.size() + 1));
  if (p) std::memcpy(p, s.c_str(), s.size() + 1);
  return p;
}

class ArrayIterator : public sentencepiece::SentenceIterator {
 public:
  ArrayIterator(const char* const* s, int n) : s_(s), n_(n) {}
  bool done() const override { return i_ >= n_; }
  void Next() override { ++i_; }
  const std::string& value() const override {
    value_ = s_[i_];
    return value_;
  }
  sentencepiece::util::Status status() const override { return {}; }

 private:
  const char* const* s_;
  int n_;
  int i_ = 0;
  mutable std::string value_;
};

}  // namespace

extern "C" {

__attribute__((visibility("default"))) int nb_spm_train(const char* const* sentences, int n,
                                                        const char* const* keys,
                                                        const char* const* values, int n_args,
                                                        char** model, std::size_t* model_size,
                                                        char** error) {
  std::unordered_map<std::string, std::string> args;
  for (int i = 0; i < n_args; ++i) args[keys[i]] = values[i];
  ArrayIterator it(sentences, n);
  std::string out;
  const auto status = sentencepiece::SentencePieceTrainer::Train(args, &it, &out);
  if (!status.ok()) {
    *error = copyOut(status.ToString());
    return 1;
  }
  *model = static_cast<char*>(std::malloc(out.size() ? out.size() : 1));
  std::memcpy(*model, out.data(), out.size());
  *model_size = out.size();
  return 0;
}

__attribute__((visibility("default"))) void* nb_spm_load(const char* model, std::size_t size,
                                                         char** error) {
  auto* sp = new sentencepiece::SentencePieceProcessor();
  const auto status = sp->LoadFromSerializedProto(std::string(model, size));
  if (!status.ok()) {
    *error = copyOut(status.ToString());
    delete sp;
    return nullptr;
  }
  return sp;
}

__attribute__((visibility("default"))) int nb_spm_encode(void* sp, const char* text, int* ids,
                                                         int max_ids) {
  std::vector<int> v;
  static_cast<sentencepiece::SentencePieceProcessor*>(sp)->Encode(text, &v);
  for (std::size_t i = 0; i < v.size() && static_cast<int>(i) < max_ids; ++i) ids[i] = v[i];
  return static_cast<int>(v.size());
}

__attribute__((visibility("default"))) int nb_spm_piece_to_id(void* sp, const char* piece) {
  return static_cast<sentencepiece::SentencePieceProcessor*>(sp)->PieceToId(piece);
}

__attribute__((visibility("default"))) int nb_spm_info(void* sp, int what) {
  auto* p = static_cast<sentencepiece::SentencePieceProcessor*>(sp);
  switch (what) {
    case 0:
      return p->GetPieceSize();
    case 1:
      return p->pad_id();
    case 2:
      return p->eos_id();
    default:
      return p->unk_id();
  }
}

__attribute__((visibility("default"))) void nb_spm_free(void* sp) {
  delete static_cast<sentencepiece::SentencePieceProcessor*>(sp);
}

__attribute__((visibility("default"))) void nb_spm_free_buffer(char* p) { std::free(p); }

}  // extern "C"
