# navbridge world (docs/worlds.md)
name: house0005
units: metres
up_axis: z
scale: 1.0
mesh: house.glb
connectivity: connectivity.json
objects: objects.json
episodes:
  val_unseen_r2r: episodes/val_unseen_r2r.json
  val_unseen_rxr: episodes/val_unseen_rxr.json
provenance:
  floors: "2"
  generator: "navbridge worldgen 0.1.2"
  r2r_paths: "60"
  rooms: "8-11"
  rxr_paths: "30"
  seed: "5"
  split: "unseen"
