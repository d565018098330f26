name: bench
kind: bench
title: "Throughput, MFU and chunk latency"
description: >-
  The printout of `dlam-experiment bench` (one run per block), one subsection per kind of CPU,
  each in the precision `precision=auto` chooses there (timings compare only within a subsection):
  the pretraining configuration of the tables above (early fusion, batch 16, one thread) and the
  CPU preset as shipped (late fusion, batch 32) at one and two threads and compiled;
  `time_outside_matmuls` is the share of a profiled step spent in element-wise ops, copies and
  reductions, `matmul_only_mfu` the MFU if those took no time. `policy_chunk_latency` is the
  flow-matching actor's chunk generation at batch 1 (eager and compiled, in fp32 and, where the
  printout has them, bf16, alternating in one run). The wall-clock throughput of the actual runs is
  in each benchmark's cost table.
# how the section names each kind of CPU (dlam.bench.timing.cpu_kind): a heading and what
# precision=auto runs there
cpu_kinds:
  amx:
    heading: "Intel Xeon with AMX"
    note: >-
      `precision=auto` runs bf16 here. These printouts predate the line naming the CPU; their
      one-thread bf16 matmul peak, far above the fp32 rate of any AVX CPU, is AMX's.
  avx512_bf16:
    heading: "CPU with AVX512-BF16"
    note: "`precision=auto` runs bf16 here."
  avx512:
    heading: "CPU with AVX-512, no native bf16"
    note: "`precision=auto` runs fp32 here."
  avx2:
    heading: "AMD EPYC with AVX2 only"
    note: "`precision=auto` runs fp32 here (bf16 is emulated)."
# python -m dlam.bench pretrain-step on the pretraining configuration the results use (CPU preset,
# early fusion, batch 16) and on the CPU preset as shipped (late fusion, batch 32; eager at 1 and 2
# threads, and torch.compile), each with the profiled split of a step, and the flow-matching
# actor's chunk latency at batch 1, on an otherwise idle machine. Each printout goes to
# <output>/<cpu kind>/<name>.txt (first line the command); pretrain-step runs in the precision
# precision=auto chooses on the CPU (bf16 only where native).
run:
  output: runs/results/bench
  bench:
    early_fusion_b16: pretrain-step --fusion early --batch-size 16 --threads 1 --steps 10 --breakdown
    late_fusion_b16: pretrain-step --fusion late --batch-size 16 --threads 1 --steps 10 --breakdown
    late_fusion_b32: pretrain-step --fusion late --batch-size 32 --threads 1 --steps 6 --breakdown
    late_fusion_b32_2threads: >-
      pretrain-step --fusion late --batch-size 32 --threads 2 --steps 6 --breakdown
    late_fusion_b32_compile: pretrain-step --fusion late --batch-size 32 --threads 1 --steps 6 --compile
    late_fusion_b32_max_autotune: >-
      pretrain-step --fusion late --batch-size 32 --threads 1 --steps 6 --compile
      --compile-mode max-autotune
    policy_chunk_latency: policy --threads 1 --repeats 30
