#include "parasafe/classifier.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

namespace parasafe {

namespace {

// Little-endian fields, read independently of the machine's byte order
struct Reader {
  const std::uint8_t* p;
  std::size_t size, pos = 0;
  bool short_read = false;

  bool has(std::size_t n) const { return !short_read && n <= size - pos; }
  std::uint32_t u32() {
    if (!has(4)) return short_read = true, 0u;
    std::uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v |= std::uint32_t(p[pos + k]) << (8 * k);
    pos += 4;
    return v;
  }
  std::int32_t i32() {
    const std::uint32_t u = u32();
    std::int32_t v;
    std::memcpy(&v, &u, 4);
    return v;
  }
  double f64() {
    if (!has(8)) return short_read = true, 0.0;
    std::uint64_t u = 0;
    for (int k = 0; k < 8; ++k) u |= std::uint64_t(p[pos + k]) << (8 * k);
    pos += 8;
    double v;
    std::memcpy(&v, &u, 8);
    return v;
  }
  std::string str() {
    const std::uint32_t n = u32();
    if (n > 256 || !has(n)) return short_read = true, std::string();
    std::string s(reinterpret_cast<const char*>(p + pos), n);
    pos += n;
    return s;
  }
};

struct RawNet {  // one network as the file gives it (scikit-learn's arrays)
  std::string name;
  std::uint32_t activation = 0, output = 0;
  std::vector<int> classes;
  std::vector<std::string> features;
  std::vector<int> columns;  // feature indices in contact_features
  std::vector<double> mean, scale;
  std::vector<int> n_in, n_out;
  std::vector<std::vector<double>> W, b;  // W[k][i * n_out + j] = coefs_[k][i, j]
};

FnnLoad fail(FnnStatus s, int network, int layer, std::string detail) {
  FnnLoad r;
  r.status = s;
  r.network = network;
  r.layer = layer;
  r.detail = std::move(detail);
  return r;
}

std::string net_name(int j) { return std::string("network '") + kFnnNetworkNames[j] + "'"; }

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double a) { return std::isfinite(a); });
}

FnnLoad read_net(Reader& in, int j, RawNet& net) {
  const auto truncated = [&] { return fail(FnnStatus::kTruncated, j, -1, net_name(j) + ": the file ends early"); };
  net.name = in.str();
  if (in.short_read) return truncated();
  if (net.name != kFnnNetworkNames[j])
    return fail(FnnStatus::kBadNetwork, j, -1,
                "network " + std::to_string(j) + " is '" + net.name + "', expected '" + kFnnNetworkNames[j] + "'");
  net.activation = in.u32();
  net.output = in.u32();
  const std::uint32_t n_classes = in.u32();
  if (in.short_read) return truncated();
  if (n_classes > 16) return fail(FnnStatus::kBadClasses, j, -1, net_name(j) + ": " + std::to_string(n_classes) + " classes");
  for (std::uint32_t k = 0; k < n_classes; ++k) net.classes.push_back(in.i32());
  const std::uint32_t n_inputs = in.u32();
  if (in.short_read) return truncated();
  if (n_inputs > std::uint32_t(kFeatures))
    return fail(FnnStatus::kBadShape, j, -1, net_name(j) + ": " + std::to_string(n_inputs) + " inputs, the core computes " +
                                                 std::to_string(kFeatures) + " features");
  for (std::uint32_t k = 0; k < n_inputs; ++k) net.features.push_back(in.str());
  for (std::uint32_t k = 0; k < n_inputs; ++k) net.mean.push_back(in.f64());
  for (std::uint32_t k = 0; k < n_inputs; ++k) net.scale.push_back(in.f64());
  const std::uint32_t n_layers = in.u32();
  if (in.short_read) return truncated();
  if (n_layers > std::uint32_t(kMaxStackDepth) + 1)
    return fail(FnnStatus::kTooWide, j, -1, net_name(j) + ": " + std::to_string(n_layers) + " layers, at most " +
                                                std::to_string(kMaxStackDepth + 1));
  for (std::uint32_t k = 0; k < n_layers; ++k) {
    const std::uint32_t a = in.u32(), c = in.u32();
    if (in.short_read || a == 0 || c == 0 || a > 1u << 16 || c > 1u << 16 ||
        !in.has(8 * (std::size_t(a) * c + c)))
      return fail(FnnStatus::kTruncated, j, int(k), net_name(j) + ": layer " + std::to_string(k) + " ends early");
    net.n_in.push_back(int(a));
    net.n_out.push_back(int(c));
    std::vector<double> W(std::size_t(a) * c), b(c);
    for (double& v : W) v = in.f64();
    for (double& v : b) v = in.f64();
    net.W.push_back(std::move(W));
    net.b.push_back(std::move(b));
  }
  if (in.short_read) return truncated();
  return FnnLoad{};
}

FnnLoad check_net(RawNet& net, int j) {
  const std::string who = net_name(j);
  if (net.activation != std::uint32_t(FnnActivation::kTanh))
    return fail(FnnStatus::kBadActivation, j, -1, who + ": hidden activation " + std::to_string(net.activation) +
                                                      ", this core runs tanh (0) only");
  const auto& c = net.classes;
  const auto has = [&](int v) { return std::count(c.begin(), c.end(), v) == 1; };
  if (j == 0 && !(c.size() == 2 && has(0) && has(1)))
    return fail(FnnStatus::kBadClasses, j, -1, who + ": classes must be 0 (collision) and 1 (clamping)");
  if (j == 1) {
    bool ok = c.size() >= 2 && c.size() <= std::size_t(kChains);
    for (int v : c) ok = ok && v >= 1 && v <= kChains && has(v);
    if (!ok) return fail(FnnStatus::kBadClasses, j, -1, who + ": classes must be 2 or 3 distinct chains 1..3");
  }
  const int n_classes = int(c.size());
  if (net.features.empty()) return fail(FnnStatus::kBadShape, j, -1, who + ": no inputs");
  for (std::size_t k = 0; k < net.features.size(); ++k) {
    const int col = feature_index(net.features[k].c_str());
    if (col < 0) return fail(FnnStatus::kUnknownFeature, j, -1, who + ": unknown feature '" + net.features[k] + "'");
    if (std::count(net.columns.begin(), net.columns.end(), col) > 0)
      return fail(FnnStatus::kDuplicateFeature, j, -1, who + ": feature '" + net.features[k] + "' given twice");
    net.columns.push_back(col);
  }
  if (!all_finite(net.mean) || !all_finite(net.scale))
    return fail(FnnStatus::kNonFinite, j, -1, who + ": a scaler mean or scale is not finite");
  for (std::size_t k = 0; k < net.scale.size(); ++k)
    if (net.scale[k] <= 0.0)
      return fail(FnnStatus::kBadScale, j, -1,
                  who + ": scale of '" + net.features[k] + "' is " + std::to_string(net.scale[k]) + ", must be > 0");
  const std::size_t n_layers = net.W.size();
  if (n_layers < 2)
    return fail(FnnStatus::kBadShape, j, -1,
                who + ": " + std::to_string(n_layers) + " layers, an MLP has at least one hidden layer");
  if (net.n_in[0] != int(net.features.size()))
    return fail(FnnStatus::kBadShape, j, 0,
                who + ": " + std::to_string(net.n_in[0]) + " inputs, " + std::to_string(net.features.size()) +
                    " features named");
  for (std::size_t k = 0; k < n_layers; ++k) {
    if (k > 0 && net.n_in[k] != net.n_out[k - 1])
      return fail(FnnStatus::kBadShape, j, int(k),
                  who + ": layer " + std::to_string(k) + " has " + std::to_string(net.n_in[k]) + " inputs after " +
                      std::to_string(net.n_out[k - 1]) + " outputs");
    if (!all_finite(net.W[k]) || !all_finite(net.b[k]))
      return fail(FnnStatus::kNonFinite, j, int(k), who + ": layer " + std::to_string(k) + " has a non-finite weight");
  }
  const int last = net.n_out[n_layers - 1];
  if (net.output == std::uint32_t(FnnOutput::kLogistic)) {
    if (n_classes != 2 || last != 1)
      return fail(FnnStatus::kBadOutput, j, int(n_layers) - 1, who + ": a logistic output is one unit for two classes");
  } else if (net.output == std::uint32_t(FnnOutput::kSoftmax)) {
    if (last != n_classes)
      return fail(FnnStatus::kBadOutput, j, int(n_layers) - 1,
                  who + ": " + std::to_string(last) + " outputs for " + std::to_string(n_classes) + " classes");
  } else {
    return fail(FnnStatus::kBadOutput, j, -1, who + ": unknown output " + std::to_string(net.output));
  }
  return FnnLoad{};
}

// One network's layers as dense rows x (cols + 1) matrices acting on [input, 1]: the first reads
// the whole feature vector with the scaler folded in, (z_c - mean) / scale W0 + b0 =
// z_c (W0 / scale) + (b0 - (mean / scale) W0); a logistic output becomes the softmax of (0, a).
struct DenseLayer {
  int rows = 0, cols = 0;
  std::vector<double> M;  // row-major, rows x (cols + 1)
  double& at(int r, int c) { return M[std::size_t(r) * (cols + 1) + c]; }
  double at(int r, int c) const { return M[std::size_t(r) * (cols + 1) + c]; }
};

DenseLayer dense(int rows, int cols) {
  DenseLayer L;
  L.rows = rows;
  L.cols = cols;
  L.M.assign(std::size_t(rows) * (cols + 1), 0.0);
  return L;
}

std::vector<DenseLayer> folded(const RawNet& net) {
  std::vector<DenseLayer> out;
  const std::size_t n = net.W.size();
  for (std::size_t k = 0; k < n; ++k) {
    const int a = net.n_in[k], c = net.n_out[k];
    const auto W = [&](int i, int o) { return net.W[k][std::size_t(i) * c + o]; };
    const bool logistic = k + 1 == n && net.output == std::uint32_t(FnnOutput::kLogistic);
    DenseLayer L = dense(logistic ? 2 : c, k == 0 ? kFeatures : a);
    for (int o = 0; o < c; ++o) {
      const int r = logistic ? 1 : o;  // row 0 of a logistic output stays zero: the softmax of (0, a)
      if (k == 0) {
        double shift = 0.0;  // (mean / scale) W0
        for (int i = 0; i < a; ++i) shift += net.mean[i] / net.scale[i] * W(i, o);
        for (int i = 0; i < a; ++i) L.at(r, net.columns[i]) = W(i, o) / net.scale[i];
        L.at(r, L.cols) = net.b[k][o] - shift;
      } else {
        for (int i = 0; i < a; ++i) L.at(r, i) = W(i, o);
        L.at(r, L.cols) = net.b[k][o];
      }
    }
    out.push_back(std::move(L));
  }
  return out;
}

}  // namespace

FnnLoad FnnClassifier::parse(const std::uint8_t* data, std::size_t size) {
  if (size < sizeof(kFnnMagic) + 8 || std::memcmp(data, kFnnMagic, sizeof(kFnnMagic)) != 0)
    return fail(FnnStatus::kBadMagic, -1, -1, "not a parasafe classifier weights file (no PSFNN header)");
  Reader in{data, size - 4};
  in.pos = sizeof(kFnnMagic);
  const std::uint32_t version = in.u32();
  if (version != kFnnVersion)
    return fail(FnnStatus::kBadVersion, -1, -1,
                "weights file version " + std::to_string(version) + ", this core reads version " +
                    std::to_string(kFnnVersion));
  Reader tail{data, size};
  tail.pos = size - 4;
  const std::uint32_t stored = tail.u32(), actual = crc32(data, size - 4);
  if (stored != actual) return fail(FnnStatus::kBadChecksum, -1, -1, "checksum mismatch: the file is damaged or truncated");
  const std::uint32_t n_networks = in.u32();
  if (n_networks != std::uint32_t(kFnnNetworks))
    return fail(FnnStatus::kBadNetwork, -1, -1,
                std::to_string(n_networks) + " networks, expected " + std::to_string(kFnnNetworks) +
                    " (clamping, chain)");
  std::array<RawNet, kFnnNetworks> raw;
  for (int j = 0; j < kFnnNetworks; ++j) {
    FnnLoad r = read_net(in, j, raw[j]);
    if (!r.ok()) return r;
    r = check_net(raw[j], j);
    if (!r.ok()) return r;
  }
  if (in.pos != in.size)
    return fail(FnnStatus::kTrailingBytes, -1, -1, std::to_string(in.size - in.pos) + " bytes after the last network");

  // Both networks as one stack. Layer k holds layer k of every network that has one, then identity
  // rows carrying the last hidden output of a network that has already ended (no tanh on those:
  // they come last), so the pair costs the products of the deeper network alone, with the same
  // arithmetic per network (an identity row adds 0.0 times the others).
  std::array<std::vector<DenseLayer>, kFnnNetworks> nets;
  std::array<std::size_t, kFnnNetworks> depth{};
  for (int j = 0; j < kFnnNetworks; ++j) {
    nets[j] = folded(raw[j]);
    depth[j] = nets[j].size() - 1;  // hidden layers
  }
  const std::size_t max_depth = std::max(depth[0], depth[1]);
  if (max_depth > std::size_t(kMaxStackDepth))
    return fail(FnnStatus::kTooWide, -1, -1, std::to_string(max_depth) + " hidden layers, at most " +
                                                 std::to_string(kMaxStackDepth));
  std::array<int, kFnnNetworks> start{0, 0}, width{kFeatures, kFeatures};  // each network's rows in the previous output
  int n_prev = kFeatures;
  std::vector<Layer> layers;
  for (std::size_t k = 0; k < max_depth; ++k) {
    int rows = 0, n_tanh = 0;
    std::array<int, kFnnNetworks> w{};
    for (int j = 0; j < kFnnNetworks; ++j) {
      w[j] = k < depth[j] ? nets[j][k].rows : width[j];
      rows += w[j];
      if (k < depth[j]) n_tanh += w[j];
    }
    if (rows > kMaxStackWidth)
      return fail(FnnStatus::kTooWide, -1, int(k),
                  "layer " + std::to_string(k) + " of the stack has " + std::to_string(rows) + " rows, at most " +
                      std::to_string(kMaxStackWidth));
    Layer L;
    L.rows = rows;
    L.cols = n_prev;
    L.n_tanh = n_tanh;
    L.M.assign(std::size_t(rows) * (n_prev + 1), 0.0);
    L.first.assign(rows, 0);
    L.count.assign(rows, 0);
    std::array<int, kFnnNetworks> new_start{};
    int row = 0;
    for (int pass = 0; pass < 2; ++pass)  // the active networks first, then the carried ones
      for (int j = 0; j < kFnnNetworks; ++j) {
        const bool active = k < depth[j];
        if (active != (pass == 0)) continue;
        for (int r = 0; r < w[j]; ++r) {
          double* dst = &L.M[std::size_t(row + r) * (n_prev + 1)];
          if (active) {
            const DenseLayer& src = nets[j][k];
            for (int c = 0; c < src.cols; ++c) dst[start[j] + c] = src.at(r, c);
            dst[n_prev] = src.at(r, src.cols);
            L.first[row + r] = start[j];
            L.count[row + r] = src.cols;
          } else {
            dst[start[j] + r] = 1.0;
            L.first[row + r] = start[j] + r;
            L.count[row + r] = 1;
          }
        }
        new_start[j] = row;
        row += w[j];
      }
    start = new_start;
    width = w;
    n_prev = rows;
    layers.push_back(std::move(L));
  }
  Layer out;
  out.cols = n_prev;
  for (int j = 0; j < kFnnNetworks; ++j) out.rows += nets[j].back().rows;
  out.M.assign(std::size_t(out.rows) * (n_prev + 1), 0.0);
  out.first.assign(out.rows, 0);
  out.count.assign(out.rows, 0);
  std::array<Net, kFnnNetworks> info;
  int row = 0;
  for (int j = 0; j < kFnnNetworks; ++j) {
    const DenseLayer& o = nets[j].back();
    for (int r = 0; r < o.rows; ++r) {
      double* dst = &out.M[std::size_t(row + r) * (n_prev + 1)];
      for (int c = 0; c < o.cols; ++c) dst[start[j] + c] = o.at(r, c);
      dst[n_prev] = o.at(r, o.cols);
      out.first[row + r] = start[j];
      out.count[row + r] = o.cols;
    }
    info[j].features = raw[j].features;
    info[j].classes = raw[j].classes;
    info[j].depth = raw[j].W.size();
    info[j].out_start = row;
    info[j].out_rows = o.rows;
    row += o.rows;
  }
  // tanh bounds every hidden output to [-1, 1], so |a_k| <= sum_j |W_kj| + |b_k|
  double bound = 0.0;
  for (int r = 0; r < out.rows; ++r) {
    double s = 0.0;
    for (int c = 0; c <= out.cols; ++c) s += std::abs(out.M[std::size_t(r) * (out.cols + 1) + c]);
    bound = std::max(bound, s);
  }
  if (bound > kMaxActivation)
    return fail(FnnStatus::kTooLarge, -1, -1,
                "output weights too large: |activation| up to " + std::to_string(int(std::lround(bound))) + " > " +
                    std::to_string(int(kMaxActivation)));
  for (Layer& L : layers) L.pack();
  out.pack();
  layers_ = std::move(layers);
  out_ = std::move(out);
  nets_ = std::move(info);
  const auto& cc = nets_[0].classes;
  clamp_row_ = nets_[0].out_start + int(std::find(cc.begin(), cc.end(), 1) - cc.begin());
  return FnnLoad{};
}

FnnLoad FnnClassifier::load(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return fail(FnnStatus::kCannotRead, -1, -1, "cannot read the file");
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) return fail(FnnStatus::kCannotRead, -1, -1, "cannot read the file");
  return parse(bytes.data(), bytes.size());
}

void FnnClassifier::Layer::pack() {
  offset.assign(rows, 0);
  packed.clear();
  for (int r = 0; r < rows; ++r) {
    const double* m = &M[std::size_t(r) * (cols + 1)];
    offset[r] = int(packed.size());
    packed.insert(packed.end(), m + first[r], m + first[r] + count[r]);
    packed.push_back(m[cols]);
  }
  M = std::vector<double>();
}

double FnnClassifier::row_times(const Layer& L, int r, const double* h) {
  // row r of L times [h, 1]: the columns its network reads (the others hold zeros), then the bias
  // in four interleaved partial sums (a BLAS dot product's order; one chain of dependent additions
  // would wait on each)
  const double* m = &L.packed[L.offset[r]];
  const double* x = h + L.first[r];
  const int n = L.count[r];
  double s[4] = {0.0, 0.0, 0.0, 0.0};
  int k = 0;
  for (; k + 4 <= n; k += 4)
    for (int j = 0; j < 4; ++j) s[j] += m[k + j] * x[k + j];
  for (; k < n; ++k) s[k % 4] += m[k] * x[k];
  return ((s[0] + s[1]) + (s[2] + s[3])) + m[n];
}

void FnnClassifier::probabilities(const Features& z, double* p_clamp, double* p_chain) const {
  std::array<double, kMaxStackWidth + 1> a, b;  // [state, 1] of the previous and this layer
  for (int k = 0; k < kFeatures; ++k) a[k] = z[k];
  a[kFeatures] = 1.0;
  double* h = a.data();
  double* next = b.data();
  for (const Layer& L : layers_) {
    for (int r = 0; r < L.rows; ++r) {
      const double s = row_times(L, r, h);
      next[r] = r < L.n_tanh ? std::tanh(s) : s;
    }
    next[L.rows] = 1.0;
    std::swap(h, next);
  }
  // e^a per output row (no max shift: |a| <= kMaxActivation), normalised per network
  for (int r = 0; r < out_.rows; ++r) next[r] = std::exp(row_times(out_, r, h));
  double* dst[kFnnNetworks] = {p_clamp, p_chain};
  for (int j = 0; j < kFnnNetworks; ++j) {
    const Net& net = nets_[j];
    double sum = 0.0;
    for (int r = 0; r < net.out_rows; ++r) sum += next[net.out_start + r];
    for (int r = 0; r < net.out_rows; ++r) dst[j][r] = next[net.out_start + r] / sum;
  }
}

Classification FnnClassifier::classify(const Features& z) const {
  Classification c;
  if (!loaded()) return c;
  std::array<double, 2> pc;
  std::array<double, kChains> pch{};
  probabilities(z, pc.data(), pch.data());
  c.p_clamping = pc[clamp_row_ - nets_[0].out_start];
  const std::vector<int>& chains = nets_[1].classes;
  int best = 0;  // the first of equal maxima, in class order
  for (std::size_t k = 0; k < chains.size(); ++k) {
    c.p_chain[chains[k] - 1] = pch[k];
    if (pch[k] > pch[best]) best = int(k);
  }
  c.clamping = c.p_clamping > 0.5;
  c.chain = c.clamping ? chains[best] : 0;
  return c;
}

Classification OracleClassifier::classify() const {
  Classification c;
  c.clamping = clamping;
  c.chain = clamping ? chain : 0;
  c.p_clamping = clamping ? 1.0 : 0.0;
  return c;
}

}  // namespace parasafe
