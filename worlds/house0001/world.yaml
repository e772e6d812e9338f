# navbridge world (docs/worlds.md)
name: house0001
units: metres
up_axis: z
scale: 1.0
mesh: house.glb
connectivity: connectivity.json
objects: objects.json
episodes:
  train_r2r: episodes/train_r2r.json
  train_rxr: episodes/train_rxr.json
  val_seen_r2r: episodes/val_seen_r2r.json
  val_seen_rxr: episodes/val_seen_rxr.json
provenance:
  floors: "1"
  generator: "navbridge worldgen 0.1.2"
  r2r_paths: "60"
  rooms: "6-9"
  rxr_paths: "30"
  seed: "1"
  split: "seen"
