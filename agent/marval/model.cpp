#include "agent/marval/model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "agent/directions.h"
#include "sim/core/error.h"
#include "sim/core/rng.h"

namespace navbridge::agent::marval {
namespace F = torch::nn::functional;

namespace {

constexpr std::int64_t kIgnore = -100;

// A pre-layer-norm transformer encoder layer whose attention takes an additive bias
// [B, heads, L, L] (undefined: none).
class EncoderLayerImpl : public torch::nn::Module {
 public:
  EncoderLayerImpl(int d, int heads, int ff, double dropout) : heads_(heads) {
    norm1_ = register_module("norm1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
    qkv_ = register_module("qkv", torch::nn::Linear(d, 3 * d));
    out_ = register_module("out", torch::nn::Linear(d, d));
    norm2_ = register_module("norm2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
    ff1_ = register_module("ff1", torch::nn::Linear(d, ff));
    ff2_ = register_module("ff2", torch::nn::Linear(ff, d));
    drop_ = register_module("drop", torch::nn::Dropout(dropout));
  }

  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& bias) {
    const std::int64_t b = x.size(0), l = x.size(1), d = x.size(2);
    const std::int64_t dh = d / heads_;
    auto qkv = qkv_(norm1_(x)).view({b, l, 3, heads_, dh}).permute({2, 0, 3, 1, 4});
    // [B h, L, dh] each; the scale goes into q (smaller than the scores) and the bias into the
    // product (baddbmm), so the [B h, L, L] scores are written once.
    const auto q = (qkv[0] / std::sqrt(static_cast<double>(dh))).reshape({b * heads_, l, dh});
    const auto k = qkv[1].reshape({b * heads_, l, dh}), v = qkv[2].reshape({b * heads_, l, dh});
    const auto scores =
        bias.defined() ? torch::baddbmm(bias.expand({b, heads_, l, l}).reshape({b * heads_, l, l}),
                                        q, k.transpose(1, 2))
                       : torch::bmm(q, k.transpose(1, 2));
    const auto attn = drop_(torch::softmax(scores, -1));
    const auto ctx =
        torch::bmm(attn, v).view({b, heads_, l, dh}).transpose(1, 2).reshape({b, l, d});
    auto y = x + drop_(out_(ctx));
    return y + drop_(ff2_(drop_(F::gelu(ff1_(norm2_(y))))));
  }

 private:
  std::int64_t heads_;
  torch::nn::LayerNorm norm1_{nullptr}, norm2_{nullptr};
  torch::nn::Linear qkv_{nullptr}, out_{nullptr}, ff1_{nullptr}, ff2_{nullptr};
  torch::nn::Dropout drop_{nullptr};
};
TORCH_MODULE(EncoderLayer);

torch::nn::Sequential mlp(int d, int out) {
  return torch::nn::Sequential(torch::nn::Linear(d, d), torch::nn::GELU(),
                               torch::nn::Linear(d, out));
}

torch::Tensor longTensor(const std::vector<std::int64_t>& v, std::vector<std::int64_t> shape) {
  return torch::tensor(v, torch::kInt64).view(shape);
}

}  // namespace

bool isLookupTable(const std::string& name) {
  static const char* const kTables[] = {
      "tok_emb.weight", "abs_emb.weight", "rel_emb.weight", "type_emb.weight", "cls",
      "type_pair_bias", "text_rel_bias",  "hist_rel_bias"};
  return std::find(std::begin(kTables), std::end(kTables), name) != std::end(kTables);
}

torch::Tensor localityBias(const ModelConfig& config) {
  const int half = config.rel_buckets / 2, exact = half / 2;
  auto bias = torch::zeros({config.rel_buckets, config.heads});
  for (int r = 0; r < config.rel_buckets; ++r) {
    const int i = r % half;
    // About the smallest distance in bucket r (relativePositionBucket, inverted).
    const double n = i < exact
                         ? i
                         : exact * std::pow(static_cast<double>(config.rel_max_distance) / exact,
                                            static_cast<double>(i - exact) / (half - exact));
    for (int h = 0; h < config.heads; ++h) {
      const double slope = std::pow(2.0, -8.0 * (h + 1) / config.heads);
      bias[r][h] = -slope * n;
    }
  }
  return bias;
}

int relativePositionBucket(int rel, int buckets, int max_distance) {
  // T5, bidirectional: half the buckets for each sign; within a half, exact buckets for small
  // distances and logarithmic ones up to max_distance.
  const int half = buckets / 2;
  int bucket = rel > 0 ? half : 0;
  const int n = std::abs(rel);
  const int exact = half / 2;
  if (n < exact) return bucket + n;
  const double scaled = std::log(static_cast<double>(n) / exact) /
                        std::log(static_cast<double>(max_distance) / exact) * (half - exact);
  return bucket + std::min(half - 1, exact + static_cast<int>(scaled));
}

Batch collate(const std::vector<const StepSample*>& samples, const ModelConfig& config,
              const MlmOptions& mlm) {
  NAVBRIDGE_CHECK(!samples.empty(), "collate needs samples");
  const auto fs = static_cast<std::size_t>(config.feature_size);
  const auto b = static_cast<std::int64_t>(samples.size());
  // Masked tokens first (they set the text length).
  std::vector<std::vector<int>> text(samples.size()), mlm_target(samples.size());
  std::int64_t t_len = 1, h_len = 0, k_len = 1;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const StepSample& s = *samples[i];
    NAVBRIDGE_CHECK(s.tokens && s.pano, "a sample needs tokens and a panorama");
    if (mlm.probability > 0.0 && mlm.rng) {
      text[i] = maskSpans(*s.tokens, mlm.probability, 3, mlm_target[i],
                          [&] { return random::canonical(*mlm.rng); });
    } else {
      text[i] = *s.tokens;
      mlm_target[i].assign(text[i].size(), -1);
    }
    t_len = std::max<std::int64_t>(t_len, static_cast<std::int64_t>(text[i].size()));
    h_len = std::max<std::int64_t>(
        h_len,
        std::min<std::int64_t>(static_cast<std::int64_t>(s.history.size()), config.max_history));
    k_len = std::max<std::int64_t>(k_len, s.candidates.count + 1);
  }
  Batch out;
  std::vector<std::int64_t> tok(static_cast<std::size_t>(b * t_len), 0),
      mlm_t(static_cast<std::size_t>(b * t_len), kIgnore);
  std::vector<std::uint8_t> tok_valid(static_cast<std::size_t>(b * t_len), 0);
  // History: distinct panoramas.
  std::map<const Pano*, std::int64_t> pano_index;
  std::vector<const Pano*> panos;
  std::vector<std::int64_t> hist_pano(static_cast<std::size_t>(b * h_len), 0),
      hist_abs(static_cast<std::size_t>(b * h_len), kStopDirectionBin),
      hist_rel(static_cast<std::size_t>(b * h_len), kStopDirectionBin);
  std::vector<float> hist_action(static_cast<std::size_t>(b * h_len) * fs, 0.0f);
  std::vector<std::uint8_t> hist_valid(static_cast<std::size_t>(b * h_len), 0);
  std::vector<float> views(static_cast<std::size_t>(b * kViews) * fs);
  std::vector<std::int64_t> view_abs(static_cast<std::size_t>(b * kViews)),
      view_rel(static_cast<std::size_t>(b * kViews));
  std::vector<float> cand(static_cast<std::size_t>(b * k_len) * fs, 0.0f);
  std::vector<std::int64_t> cand_abs(static_cast<std::size_t>(b * k_len), kStopDirectionBin),
      cand_rel(static_cast<std::size_t>(b * k_len), kStopDirectionBin);
  std::vector<std::uint8_t> cand_valid(static_cast<std::size_t>(b * k_len), 0);
  std::vector<std::int64_t> stop(static_cast<std::size_t>(b)), target(static_cast<std::size_t>(b)),
      unc(static_cast<std::size_t>(b)), progress(static_cast<std::size_t>(b));
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const StepSample& s = *samples[i];
    const auto row = static_cast<std::int64_t>(i);
    for (std::size_t j = 0; j < text[i].size(); ++j) {
      const auto at = static_cast<std::size_t>(row * t_len) + j;
      tok[at] = text[i][j];
      tok_valid[at] = 1;
      mlm_t[at] = mlm_target[i][j] < 0 ? kIgnore : mlm_target[i][j];
    }
    const std::size_t first = s.history.size() > static_cast<std::size_t>(config.max_history)
                                  ? s.history.size() - static_cast<std::size_t>(config.max_history)
                                  : 0;
    for (std::size_t j = first; j < s.history.size(); ++j) {
      const PastStep& p = s.history[j];
      NAVBRIDGE_CHECK(p.pano && p.action.size() == fs, "a history step without its data");
      auto [it, fresh] = pano_index.emplace(p.pano.get(), static_cast<std::int64_t>(panos.size()));
      if (fresh) panos.push_back(p.pano.get());
      const auto at = static_cast<std::size_t>(row * h_len) + (j - first);
      hist_pano[at] = it->second;
      hist_abs[at] = p.action_abs_bin;
      hist_rel[at] = p.action_rel_bin;
      hist_valid[at] = 1;
      std::copy(p.action.begin(), p.action.end(), hist_action.begin() + at * fs);
    }
    NAVBRIDGE_CHECK(s.pano->features.size() == kViews * fs, "a panorama of the wrong size");
    std::copy(s.pano->features.begin(), s.pano->features.end(),
              views.begin() + static_cast<std::size_t>(row * kViews) * fs);
    for (std::size_t v = 0; v < static_cast<std::size_t>(kViews); ++v) {
      view_abs[static_cast<std::size_t>(row * kViews) + v] = s.pano->abs_bin[v];
      view_rel[static_cast<std::size_t>(row * kViews) + v] = s.pano->rel_bin[v];
    }
    const CandidateSet& c = s.candidates;
    for (std::size_t k = 0; k < static_cast<std::size_t>(c.count); ++k) {
      const auto at = static_cast<std::size_t>(row * k_len) + k;
      std::copy(c.features.begin() + static_cast<std::ptrdiff_t>(k * fs),
                c.features.begin() + static_cast<std::ptrdiff_t>((k + 1) * fs),
                cand.begin() + static_cast<std::ptrdiff_t>(at * fs));
      cand_abs[at] = c.abs_bin[k];
      cand_rel[at] = c.rel_bin[k];
      cand_valid[at] = 1;
    }
    cand_valid[static_cast<std::size_t>(row * k_len + c.count)] = 1;  // STOP
    stop[i] = c.count;
    NAVBRIDGE_CHECK(s.target >= -1 && s.target <= c.count, "a target outside the candidates");
    target[i] = s.target < 0 ? kIgnore : s.target;
    unc[i] = s.target < 0 ? kIgnore
                          : (s.target == c.count ? kStopDirectionBin
                                                 : c.rel_bin[static_cast<std::size_t>(s.target)]);
    progress[i] = s.progress < 0 ? kIgnore : std::min(s.progress, config.progress_classes - 1);
  }
  std::vector<float> pano_f(panos.size() * kViews * fs);
  std::vector<std::int64_t> pano_abs(panos.size() * kViews), pano_rel(panos.size() * kViews);
  for (std::size_t p = 0; p < panos.size(); ++p) {
    std::copy(panos[p]->features.begin(), panos[p]->features.end(),
              pano_f.begin() + static_cast<std::ptrdiff_t>(p * kViews * fs));
    for (std::size_t v = 0; v < static_cast<std::size_t>(kViews); ++v) {
      pano_abs[p * kViews + v] = panos[p]->abs_bin[v];
      pano_rel[p * kViews + v] = panos[p]->rel_bin[v];
    }
  }
  const auto f = static_cast<std::int64_t>(fs);
  const auto n_panos = static_cast<std::int64_t>(panos.size());
  auto floats = [](std::vector<float>& v, std::vector<std::int64_t> shape) {
    return torch::from_blob(v.data(), shape, torch::kFloat32).clone();
  };
  auto bools = [](std::vector<std::uint8_t>& v, std::vector<std::int64_t> shape) {
    return torch::from_blob(v.data(), shape, torch::kUInt8).clone().to(torch::kBool);
  };
  out.text = longTensor(tok, {b, t_len});
  out.text_valid = bools(tok_valid, {b, t_len});
  out.mlm_target = longTensor(mlm_t, {b, t_len});
  out.panos = floats(pano_f, {n_panos, kViews, f});
  out.pano_abs = longTensor(pano_abs, {n_panos, kViews});
  out.pano_rel = longTensor(pano_rel, {n_panos, kViews});
  out.hist_pano = longTensor(hist_pano, {b, h_len});
  out.hist_action = floats(hist_action, {b, h_len, f});
  out.hist_abs = longTensor(hist_abs, {b, h_len});
  out.hist_rel = longTensor(hist_rel, {b, h_len});
  out.hist_valid = bools(hist_valid, {b, h_len});
  out.views = floats(views, {b, kViews, f});
  out.view_abs = longTensor(view_abs, {b, kViews});
  out.view_rel = longTensor(view_rel, {b, kViews});
  out.cand = floats(cand, {b, k_len, f});
  out.cand_abs = longTensor(cand_abs, {b, k_len});
  out.cand_rel = longTensor(cand_rel, {b, k_len});
  out.cand_valid = bools(cand_valid, {b, k_len});
  out.stop_index = longTensor(stop, {b});
  out.target = longTensor(target, {b});
  out.unc_target = longTensor(unc, {b});
  out.progress = longTensor(progress, {b});
  return out;
}

MarvalModelImpl::MarvalModelImpl(const ModelConfig& config) : config_(config) {
  const int d = config.d_model;
  if (config.vocab_size <= 4 || d <= 0 || config.heads <= 0 || d % config.heads != 0 ||
      config.layers <= 0 || config.history_layers <= 0 || config.feature_size <= 0) {
    throw InputError("model", "", "bad MARVAL model settings (d_model must divide by heads)");
  }
  tok_emb_ = register_module("tok_emb", torch::nn::Embedding(config.vocab_size, d));
  abs_emb_ = register_module("abs_emb", torch::nn::Embedding(kDirectionBins, d));
  rel_emb_ = register_module("rel_emb", torch::nn::Embedding(kDirectionBins, d));
  type_emb_ = register_module("type_emb", torch::nn::Embedding(kTypes, d));
  feat_proj_ = register_module("feat_proj", torch::nn::Linear(config.feature_size, d));
  feat_norm_ = register_module("feat_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
  cls_ = register_parameter("cls", torch::randn({1, 1, d}) * 0.02);
  feat_mean_ = register_buffer("feat_mean", torch::zeros({config.feature_size}));
  feat_std_ = register_buffer("feat_std", torch::ones({config.feature_size}));
  type_pair_bias_ =
      register_parameter("type_pair_bias", torch::zeros({config.heads, kTypes, kTypes}));
  text_rel_bias_ =
      register_parameter("text_rel_bias", torch::zeros({config.rel_buckets, config.heads}));
  hist_rel_bias_ =
      register_parameter("hist_rel_bias", torch::zeros({config.rel_buckets, config.heads}));
  layers_ = register_module("layers", torch::nn::ModuleList());
  for (int i = 0; i < config.layers; ++i) {
    layers_->push_back(EncoderLayer(d, config.heads, config.ff, config.dropout));
  }
  pano_layers_ = register_module("pano_layers", torch::nn::ModuleList());
  for (int i = 0; i < config.history_layers; ++i) {
    pano_layers_->push_back(EncoderLayer(d, config.heads, config.ff, config.dropout));
  }
  final_norm_ =
      register_module("final_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
  pano_norm_ = register_module("pano_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
  cand_head_ = register_module("cand_head", torch::nn::Linear(d, 1));
  unc_head_ = register_module("unc_head", mlp(d, kDirectionBins));
  progress_head_ = register_module("progress_head", mlp(d, config.progress_classes));
  dropout_ = register_module("dropout", torch::nn::Dropout(config.dropout));
  // Every embedding (token, direction, type) starts as N(0, 1), libtorch's default, so that no
  // input type drowns another in the sum before the first layer norm.
  // The relative-position tables start as a distance penalty (localityBias).
  torch::NoGradGuard no_grad;
  text_rel_bias_.copy_(localityBias(config));
  hist_rel_bias_.copy_(localityBias(config));
}

void MarvalModelImpl::setFeatureStatistics(const torch::Tensor& mean, const torch::Tensor& std) {
  NAVBRIDGE_CHECK(mean.numel() == config_.feature_size && std.numel() == config_.feature_size,
                  "feature statistics of the wrong size");
  torch::NoGradGuard no_grad;
  feat_mean_.copy_(mean.reshape({-1}).to(torch::kFloat32));
  feat_std_.copy_(std.reshape({-1}).to(torch::kFloat32));
}

torch::Tensor MarvalModelImpl::embedFeatures(const torch::Tensor& f, const torch::Tensor& abs_bin,
                                             const torch::Tensor& rel_bin) {
  return feat_norm_(feat_proj_((f - feat_mean_) / feat_std_)) + abs_emb_(abs_bin) +
         rel_emb_(rel_bin);
}

torch::Tensor MarvalModelImpl::relativeBias(const torch::Tensor& table, std::int64_t n) const {
  std::vector<std::int64_t> idx(static_cast<std::size_t>(n * n));
  for (std::int64_t i = 0; i < n; ++i) {
    for (std::int64_t j = 0; j < n; ++j) {
      idx[static_cast<std::size_t>(i * n + j)] = relativePositionBucket(
          static_cast<int>(j - i), config_.rel_buckets, config_.rel_max_distance);
    }
  }
  // [n*n, heads] -> [heads, n, n]
  return table.index_select(0, longTensor(idx, {n * n})).view({n, n, -1}).permute({2, 0, 1});
}

Output MarvalModelImpl::forward(const Batch& batch) {
  const std::int64_t b = batch.size(), t = batch.text.size(1), h = batch.hist_pano.size(1),
                     k = batch.cand.size(1), d = config_.d_model;
  auto typeEmb = [&](int type) { return type_emb_->weight[type].view({1, 1, d}); };
  std::vector<torch::Tensor> parts;
  parts.push_back(tok_emb_(batch.text) + typeEmb(kText));
  if (h > 0) {
    // Each distinct earlier panorama, encoded and mean-pooled, plus the action taken there.
    auto p = embedFeatures(batch.panos, batch.pano_abs, batch.pano_rel);
    for (const auto& layer : *pano_layers_) p = layer->as<EncoderLayer>()->forward(p, {});
    const auto pooled = pano_norm_(p).mean(1);  // [P, d]
    const auto hist = pooled.index_select(0, batch.hist_pano.flatten()).view({b, h, d}) +
                      embedFeatures(batch.hist_action, batch.hist_abs, batch.hist_rel) +
                      typeEmb(kHistory);
    parts.push_back(hist);
  }
  parts.push_back(embedFeatures(batch.views, batch.view_abs, batch.view_rel) + typeEmb(kView));
  parts.push_back(embedFeatures(batch.cand, batch.cand_abs, batch.cand_rel) + typeEmb(kCandidate));
  parts.push_back(cls_.expand({b, 1, d}) + typeEmb(kCls));
  auto x = dropout_(torch::cat(parts, 1));
  const std::int64_t l = x.size(1);

  // Attention bias: input-type pairs, relative positions in the text and in the history, and
  // padded keys.
  std::vector<std::int64_t> types;
  types.insert(types.end(), static_cast<std::size_t>(t), kText);
  types.insert(types.end(), static_cast<std::size_t>(h), kHistory);
  types.insert(types.end(), kViews, kView);
  types.insert(types.end(), static_cast<std::size_t>(k), kCandidate);
  types.push_back(kCls);
  const auto ty = longTensor(types, {l});
  auto bias = type_pair_bias_.index_select(1, ty).index_select(2, ty);  // [heads, L, L]
  bias = bias + torch::constant_pad_nd(relativeBias(text_rel_bias_, t), {0, l - t, 0, l - t});
  if (h > 0) {
    bias = bias +
           torch::constant_pad_nd(relativeBias(hist_rel_bias_, h), {t, l - t - h, t, l - t - h});
  }
  const auto valid =
      torch::cat({batch.text_valid, batch.hist_valid, torch::ones({b, kViews}, torch::kBool),
                  batch.cand_valid, torch::ones({b, 1}, torch::kBool)},
                 1);
  const auto key_mask =
      torch::zeros({b, 1, 1, l}).masked_fill(valid.logical_not().view({b, 1, 1, l}), -1e9);
  const auto full_bias = bias.unsqueeze(0) + key_mask;  // [B, heads, L, L]
  for (const auto& layer : *layers_) x = layer->as<EncoderLayer>()->forward(x, full_bias);
  x = final_norm_(x);

  Output out;
  const auto text_out = x.narrow(1, 0, t);
  const auto cand_out = x.narrow(1, t + h + kViews, k);
  const auto cls_out = x.select(1, l - 1);
  const float neg_inf = -std::numeric_limits<float>::infinity();
  const auto invalid = batch.cand_valid.logical_not();
  out.cand_logits = cand_head_(cand_out).squeeze(-1).masked_fill(invalid, neg_inf);
  out.unc_logits = unc_head_->forward(cls_out);
  const auto unc_at = out.unc_logits.gather(1, batch.cand_rel);
  out.combined_logits = (0.5 * (out.cand_logits + unc_at)).masked_fill(invalid, neg_inf);
  out.progress_logits = progress_head_->forward(cls_out);
  if (batch.mlm_target.defined() && batch.mlm_target.ne(kIgnore).any().item<bool>()) {
    out.mlm_logits = torch::matmul(text_out, tok_emb_->weight.t()) /
                     std::sqrt(static_cast<double>(config_.d_model));
  }
  return out;
}

Losses MarvalModelImpl::losses(const Batch& batch, const Output& out) const {
  Losses l;
  const auto has = batch.target.ne(kIgnore);
  l.rows = has.sum().item<std::int64_t>();
  auto ce = [](const torch::Tensor& logits, const torch::Tensor& target) {
    return F::cross_entropy(logits, target, F::CrossEntropyFuncOptions().ignore_index(kIgnore));
  };
  torch::Tensor total = torch::zeros({});
  if (l.rows > 0) {
    const auto a = ce(out.cand_logits, batch.target);
    const auto u = ce(out.unc_logits, batch.unc_target);
    total = total + a + u;
    l.action = a.item<double>();
    l.unconstrained = u.item<double>();
    const auto pred = out.combined_logits.argmax(1);
    l.accuracy = (pred.eq(batch.target) & has).sum().item<double>() / static_cast<double>(l.rows);
  }
  if (batch.progress.ne(kIgnore).any().item<bool>()) {
    const auto p = ce(out.progress_logits, batch.progress);
    total = total + p;
    l.progress = p.item<double>();
  }
  if (out.mlm_logits.defined()) {
    const auto m =
        ce(out.mlm_logits.reshape({-1, out.mlm_logits.size(2)}), batch.mlm_target.flatten());
    total = total + m;
    l.mlm = m.item<double>();
  }
  l.total = total;
  return l;
}

}  // namespace navbridge::agent::marval
