// The two classifiers of Algorithm 1 (lines 14-16): collision vs clamping, and the clamped chain.
// The networks are scikit-learn Pipeline(StandardScaler, MLPClassifier) models (tanh hidden units,
// a logistic output for two classes, softmax for more), read from the core's weights file
// (docs/classifiers.md, "The core's weights file") at construction, where they are folded into one
// stack of layers: each network's scaler into its first layer, its biases into a last column that
// multiplies a constant 1, a logistic output p = 1 / (1 + e^-a) into the softmax of (0, a), and the
// shallower network's last hidden output carried through the deeper one's extra layers by identity
// rows. classify() is then one pass of small dense products, with no heap and no exceptions.
#pragma once

#include "parasafe/crc32.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "parasafe/events.hpp"
#include "parasafe/features.hpp"

namespace parasafe {

static_assert(kFeatureCount == kFeatures, "events.hpp's feature count is contact_features'");

// |output activation| bound: e^a must neither overflow (e^709.8) nor vanish (e^-745). tanh bounds
// every hidden output to [-1, 1], so |a_k| <= sum_j |W_kj| + |b_k|: below this the softmax needs no
// max shift. A file whose output weights exceed it is refused.
constexpr double kMaxActivation = 700.0;
constexpr int kMaxStackWidth = 512;  // rows of one layer of the stack (both networks): buffers on the stack
constexpr int kMaxStackDepth = 64;   // layers of the stack

// The weights file: magic, version (docs/classifiers.md)
constexpr char kFnnMagic[8] = {'P', 'S', 'F', 'N', 'N', '\0', '\r', '\n'};
constexpr std::uint32_t kFnnVersion = 1;
enum class FnnOutput : std::uint32_t { kLogistic = 0, kSoftmax = 1 };
enum class FnnActivation : std::uint32_t { kTanh = 0 };
constexpr int kFnnNetworks = 2;  // "clamping" (classes 0 = collision, 1 = clamping), then "chain" (1..3)
constexpr std::array<const char*, kFnnNetworks> kFnnNetworkNames = {"clamping", "chain"};

// classify() answers a Classification (events.hpp): the chain only for a clamping, as in
// Algorithm 1; the chain probabilities always, p_chain[k] for chain k + 1 (NaN for a chain the
// network has no class for).

enum class FnnStatus : int {
  kOk = 0,
  kCannotRead,     // no such file, or unreadable
  kTruncated,      // the file ends inside a field
  kBadMagic,       // not a parasafe weights file
  kBadVersion,     // a format version this core does not read
  kBadChecksum,    // the CRC-32 of the contents does not match: damaged
  kTrailingBytes,  // bytes after the checksum
  kBadNetwork,     // a network name other than the expected one in its place
  kBadActivation,  // a hidden activation other than tanh
  kBadOutput,      // an output other than logistic / softmax, or not matching the classes
  kBadClasses,     // classes not as Algorithm 1 needs them
  kUnknownFeature,  // an input this core does not compute
  kDuplicateFeature,
  kBadShape,       // layer sizes that do not chain, no hidden layer, no input
  kNonFinite,      // a NaN or infinite weight, mean or scale
  kBadScale,       // a scale <= 0
  kTooWide,        // a layer of the stack wider than kMaxStackWidth, or deeper than kMaxStackDepth
  kTooLarge,       // output weights beyond kMaxActivation
};

// What load() found: the status, and where (network 0/1, layer, -1 when not applicable) with a
// one-line description (construction time: allocating is allowed there)
struct FnnLoad {
  FnnStatus status = FnnStatus::kOk;
  int network = -1;
  int layer = -1;
  std::string detail;
  bool ok() const { return status == FnnStatus::kOk; }
};

class FnnClassifier {
 public:
  // Reads, validates and folds the weights file at ``path``; on failure the classifier stays as it
  // was (empty if it was) and the status says why.
  FnnLoad load(const std::string& path);
  FnnLoad parse(const std::uint8_t* data, std::size_t size);  // the same from the file's bytes
  bool loaded() const { return !layers_.empty(); }

  // Algorithm 1, lines 14-16, for the features of contact_features (a loaded classifier; an empty
  // one answers NaN probabilities and no clamping)
  Classification classify(const Features& z) const;
  // the probabilities of every class of both networks (classes() order): p_clamp (2), p_chain (n)
  void probabilities(const Features& z, double* p_clamp_classes, double* p_chain_classes) const;

  // what the file holds, per network (0: clamping, 1: chain)
  const std::vector<std::string>& features(int network) const { return nets_[network].features; }
  const std::vector<int>& classes(int network) const { return nets_[network].classes; }
  std::size_t n_layers(int network) const { return nets_[network].depth; }

 private:
  struct Layer {  // rows x (cols + 1) acting on [h, 1]: the last column is the bias
    int rows = 0, cols = 0, n_tanh = 0;
    std::vector<double> M;  // dense, while the stack is built
    // per row, the columns its network reads, [first, first + count) (the others are zero): their
    // weights and the bias, packed at offset (what classify reads)
    std::vector<int> first, count, offset;
    std::vector<double> packed;
    void pack();
  };
  struct Net {
    std::vector<std::string> features;
    std::vector<int> classes;
    std::size_t depth = 0;
    int out_start = 0, out_rows = 0;  // its rows in the output layer
  };
  static double row_times(const Layer& L, int r, const double* h);
  std::vector<Layer> layers_;  // the hidden layers of the stack (tanh on the first n_tanh rows)
  Layer out_;                  // the output layer of the stack (softmax per network)
  std::array<Net, kFnnNetworks> nets_;
  int clamp_row_ = 0;  // the output row of class 1 (clamping)
};

// A fixed answer, the scenario's ground truth (a stand-in, not a method): probability 1 of what it
// says, no chain probabilities (NaN).
struct OracleClassifier {
  bool clamping = false;
  int chain = 0;  // 1..3 for a clamping, 0: not given
  Classification classify() const;
};


}  // namespace parasafe
