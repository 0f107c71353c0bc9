// Highway's run-time dispatch without libhwy.so: the two functions HWY_DYNAMIC_DISPATCH needs,
// hwy::SupportedTargets and hwy::GetChosenTarget, for x86. Why: libhwy.so's static
// initialiser measures the timer's resolution at load (hwy::platform::TimerResolution, ~2.5 ms
// of spinning in every process that links it, docs/benchmarks.md), and rabrl uses nothing else
// from it. The detection is Highway 1.0.3's (hwy/targets.cc, Copyright 2019 Google LLC,
// Apache-2.0): a target is supported where CPUID reports every extension of its group and the
// OS saves its registers (XCR0). Other architectures link libhwy.so (CMakeLists.txt).
#include <cpuid.h>
#include <hwy/targets.h>

#include <cstdint>

namespace hwy {
namespace {

bool IsBitSet(std::uint32_t reg, int index) { return (reg & (1U << index)) != 0; }

void Cpuid(std::uint32_t level, std::uint32_t count, std::uint32_t* abcd) {
  std::uint32_t a, b, c, d;
  __cpuid_count(level, count, a, b, c, d);
  abcd[0] = a;
  abcd[1] = b;
  abcd[2] = c;
  abcd[3] = d;
}

// The lower 32 bits of extended control register 0 (needs OSXSAVE).
std::uint32_t ReadXCR0() {
  std::uint32_t xcr0, xcr0_high;
  asm volatile(".byte 0x0F, 0x01, 0xD0" : "=a"(xcr0), "=d"(xcr0_high) : "c"(0));
  return xcr0;
}

enum Feature : int {
  kSSE,
  kSSE2,
  kSSE3,
  kSSSE3,
  kSSE41,
  kSSE42,
  kCLMUL,
  kAES,
  kAVX,
  kAVX2,
  kF16C,
  kFMA,
  kLZCNT,
  kBMI,
  kBMI2,
  kAVX512F,
  kAVX512VL,
  kAVX512DQ,
  kAVX512BW,
  kVNNI,
  kVPCLMULQDQ,
  kVBMI,
  kVBMI2,
  kVAES,
  kPOPCNTDQ,
  kBITALG,
};

constexpr std::uint64_t Bit(Feature f) { return 1ull << f; }

constexpr std::uint64_t kGroupSSSE3 = Bit(kSSE) | Bit(kSSE2) | Bit(kSSE3) | Bit(kSSSE3);
constexpr std::uint64_t kGroupSSE4 =
    Bit(kSSE41) | Bit(kSSE42) | Bit(kCLMUL) | Bit(kAES) | kGroupSSSE3;
constexpr std::uint64_t kGroupAVX2 = Bit(kAVX) | Bit(kAVX2) | Bit(kLZCNT) | Bit(kBMI) | Bit(kBMI2) |
                                     Bit(kFMA) | Bit(kF16C) | kGroupSSE4;
constexpr std::uint64_t kGroupAVX3 =
    Bit(kAVX512F) | Bit(kAVX512VL) | Bit(kAVX512DQ) | Bit(kAVX512BW) | kGroupAVX2;
constexpr std::uint64_t kGroupAVX3_DL = Bit(kVNNI) | Bit(kVPCLMULQDQ) | Bit(kVBMI) | Bit(kVBMI2) |
                                        Bit(kVAES) | Bit(kPOPCNTDQ) | Bit(kBITALG) | kGroupAVX3;

// Where CPUID reports each extension: leaf (sub-leaf 0), register (0-3 = eax, ebx, ecx, edx)
// and bit.
struct CpuidFlag {
  std::uint32_t leaf;
  int reg, bit;
  Feature feature;
};
constexpr CpuidFlag kCpuidFlags[] = {
    {1, 3, 25, kSSE},      {1, 3, 26, kSSE2},       {1, 2, 0, kSSE3},
    {1, 2, 1, kCLMUL},     {1, 2, 9, kSSSE3},       {1, 2, 12, kFMA},
    {1, 2, 19, kSSE41},    {1, 2, 20, kSSE42},      {1, 2, 25, kAES},
    {1, 2, 28, kAVX},      {1, 2, 29, kF16C},       {0x80000001U, 2, 5, kLZCNT},
    {7, 1, 3, kBMI},       {7, 1, 5, kAVX2},        {7, 1, 8, kBMI2},
    {7, 1, 16, kAVX512F},  {7, 1, 17, kAVX512DQ},   {7, 1, 30, kAVX512BW},
    {7, 1, 31, kAVX512VL}, {7, 2, 1, kVBMI},        {7, 2, 6, kVBMI2},
    {7, 2, 9, kVAES},      {7, 2, 10, kVPCLMULQDQ}, {7, 2, 11, kVNNI},
    {7, 2, 12, kBITALG},   {7, 2, 14, kPOPCNTDQ},
};

// The CPU's extensions as Feature bits: each leaf asked once (CPUID traps in a virtual
// machine), leaf 7 only where the CPU has it.
std::uint64_t CpuFeatures(bool* has_osxsave) {
  std::uint32_t abcd[4];
  Cpuid(0, 0, abcd);
  const std::uint32_t max_level = abcd[0];
  const std::uint32_t leaves[] = {1, 0x80000001U, 7};
  std::uint32_t regs[3][4] = {};
  for (int k = 0; k < 3; ++k)
    if (leaves[k] != 7 || max_level >= 7) Cpuid(leaves[k], 0, regs[k]);
  std::uint64_t flags = 0;
  for (const CpuidFlag& f : kCpuidFlags) {
    const int k = f.leaf == 1 ? 0 : f.leaf == 7 ? 2 : 1;
    if (IsBitSet(regs[k][f.reg], f.bit)) flags |= Bit(f.feature);
  }
  *has_osxsave = IsBitSet(regs[0][2], 27);
  return flags;
}

std::int64_t DetectTargets() {
  std::int64_t bits = HWY_SCALAR | HWY_EMU128;
  bool has_osxsave = false;
  const std::uint64_t flags = CpuFeatures(&has_osxsave);
  auto has = [flags](std::uint64_t group) { return (flags & group) == group; };
  if (has(kGroupAVX3_DL)) bits |= HWY_AVX3_DL;
  if (has(kGroupAVX3)) bits |= HWY_AVX3;
  if (has(kGroupAVX2)) bits |= HWY_AVX2;
  if (has(kGroupSSE4)) bits |= HWY_SSE4;
  if (has(kGroupSSSE3)) bits |= HWY_SSSE3;
  // Registers the OS does not save across context switches are unusable (without OSXSAVE
  // no AVX state is saved: stricter than Highway 1.0.3, which then trusts CPUID).
  if (!has_osxsave) bits &= ~(HWY_AVX2 | HWY_AVX3 | HWY_AVX3_DL);
  if (has_osxsave) {
    const std::uint32_t xcr0 = ReadXCR0();
    const std::int64_t min_avx3 = HWY_AVX3 | HWY_AVX3_DL;
    const std::int64_t min_avx2 = HWY_AVX2 | min_avx3;
    if (!IsBitSet(xcr0, 1)) bits &= ~(HWY_SSSE3 | HWY_SSE4 | min_avx2);  // XMM
    if (!IsBitSet(xcr0, 2)) bits &= ~min_avx2;                           // YMM
    if (!IsBitSet(xcr0, 5) || !IsBitSet(xcr0, 6) || !IsBitSet(xcr0, 7))  // opmask, ZMM
      bits &= ~min_avx3;
  }
  return bits;
}

}  // namespace

int64_t SupportedTargets() {
  const std::int64_t targets = DetectTargets();
  return targets == 0 ? HWY_STATIC_TARGET : targets;
}

ChosenTarget& GetChosenTarget() {
  static ChosenTarget chosen_target;
  return chosen_target;
}

}  // namespace hwy
