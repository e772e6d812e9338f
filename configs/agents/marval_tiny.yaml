# MARVAL, tiny (navbridge train --config configs/agents/marval_tiny.yaml; docs/marval.md):
# 4 layers of width 128, trained in about an hour on two CPU cores (55 min to 1 h 40 min by
# machine). Paths are relative to the directory navbridge train runs in (the repository root).
name: marval_tiny
seed: 1
out: agent/models/marval_tiny.pt
work_dir: build/train/marval_tiny
threads: 2
checkpoint_every: 100
log_every: 50
max_actions: 20

model:
  d_model: 128
  layers: 4
  heads: 4
  ff: 512
  history_layers: 1
  dropout: 0.0  # about 1.5 passes over the episodes: nothing to regularise against
  max_text_tokens: 96
  max_history: 16

tokenizer:
  vocab_size: 600

# Views as the checkpoint sees them; eval renders the same for --agent marval:FILE.
features:
  extractor: semantic
  width: 112
  height: 112
  vfov_deg: 60
  camera_height_m: 1.25

pretrain:
  worlds: {count: 150, first_seed: 1000, two_storeys_every: 4, rooms: 5-12, r2r: 60, rxr: 30}
  steps: 4000
  episodes_per_batch: 16
  max_samples_per_batch: 64
  lr: 0.001
  table_lr_scale: 10
  bucket_tokens: 16  # batches of one instruction length: 1.45x the steps an hour
  warmup: 100
  weight_decay: 0.01
  mlm_probability: 0.15
  update: all

finetune:
  worlds: [worlds/house0001, worlds/house0002, worlds/house0003]
  episode_sets: [train_r2r, train_rxr]
  steps: 100
  episodes_per_batch: 8
  lr: 0.001
  warmup: 10
  update: embeddings

dagger:
  iterations: 1
  episodes: 200
  steps: 100
  episodes_per_batch: 8
  lr: 0.001
  warmup: 10
  update: embeddings

# Generated unseen worlds (not the bundled val_unseen ones) for the progress reports.
validation:
  worlds: {count: 3, first_seed: 900000, two_storeys_every: 3, rooms: 5-12, r2r: 30, rxr: 10}
  episodes: 100
