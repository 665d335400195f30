# Datasets of paper-repro: what each stands in for, how it is generated, and the statistics that
# `paper-repro data verify` checks (rounded means of the DC spectrum, the window photo and the
# ground truth). Generate them with `make data SIZE=128` (or the `cli` line of each entry); after a
# change to the simulator, `paper-repro data summarize --size 128` rewrites the statistics.
schema_version: 1
datasets:
- id: paper_128
  stands_in_for: the sheet of white paper of the monitor calibration (App. A)
  sample: paper
  size: 128
  seed: 0
  generator: paper_repro.simulate.capture.simulate (default Quadrature, Camera)
  store: paper_128.zarr
  make: make data SIZE=128
  cli: paper-repro simulate paper --size 128 --seed 0 --out data/paper_128.zarr
  summary:
    mean_dc:
    - 0.016065
    - 0.016065
    - 0.016053
    mean_window_photo:
    - 0.017283
    - 0.017282
    - 0.017271
    mean_a_d:
    - 0.800116
    - 0.800116
    - 0.800116
    mean_a_s:
    - 0.0
    - 0.0
    - 0.0
    mean_sigma: 0.3
- id: paper_laptop_128
  stands_in_for: 'the same white paper in front of the laptop screen: BLUEBOOK''s monitor calibration'
  sample: paper_laptop
  size: 128
  seed: 0
  generator: paper_repro.simulate.capture.simulate (default Quadrature, Camera)
  store: paper_laptop_128.zarr
  make: make data SIZE=128
  cli: paper-repro simulate paper_laptop --size 128 --seed 0 --out data/paper_laptop_128.zarr
  summary:
    mean_dc:
    - 0.010156
    - 0.010156
    - 0.010146
    mean_window_photo:
    - 0.011412
    - 0.01141
    - 0.011401
    mean_a_d:
    - 0.800116
    - 0.800116
    - 0.800116
    mean_a_s:
    - 0.0
    - 0.0
    - 0.0
    mean_sigma: 0.3
- id: mix_128
  stands_in_for: 'MIX (Sec. 8, Fig. 6-7): paper, cardboard, tape, pencil marks, steep slopes'
  sample: mix
  size: 128
  seed: 0
  generator: paper_repro.simulate.capture.simulate (default Quadrature, Camera)
  store: mix_128.zarr
  make: make data SIZE=128
  cli: paper-repro simulate mix --size 128 --seed 0 --out data/mix_128.zarr
  summary:
    mean_dc:
    - 0.072379
    - 0.074488
    - 0.070745
    mean_window_photo:
    - 0.073549
    - 0.075595
    - 0.07174
    mean_a_d:
    - 0.639556
    - 0.591398
    - 0.523268
    mean_a_s:
    - 0.153719
    - 0.163143
    - 0.156075
    mean_sigma: 0.180723
- id: pynchon_128
  stands_in_for: 'PYNCHON: worn glossy plastic book cover, scratches and scuffs, heavy-tailed lobes'
  sample: pynchon
  size: 128
  seed: 0
  generator: paper_repro.simulate.capture.simulate (default Quadrature, Camera)
  store: pynchon_128.zarr
  make: make data SIZE=128
  cli: paper-repro simulate pynchon --size 128 --seed 0 --out data/pynchon_128.zarr
  summary:
    mean_dc:
    - 0.361441
    - 0.354342
    - 0.35302
    mean_window_photo:
    - 0.363535
    - 0.355892
    - 0.354477
    mean_a_d:
    - 0.632458
    - 0.275795
    - 0.213602
    mean_a_s:
    - 0.800031
    - 0.800031
    - 0.800031
    mean_sigma: 0.025759
- id: eco_128
  stands_in_for: 'ECO: heavy paper jacket with debossed letters, a shiny swirl, very wide specular'
  sample: eco
  size: 128
  seed: 0
  generator: paper_repro.simulate.capture.simulate (default Quadrature, Camera)
  store: eco_128.zarr
  make: make data SIZE=128
  cli: paper-repro simulate eco --size 128 --seed 0 --out data/eco_128.zarr
  summary:
    mean_dc:
    - 0.04843
    - 0.0497
    - 0.046125
    mean_window_photo:
    - 0.04951
    - 0.050875
    - 0.047031
    mean_a_d:
    - 0.549315
    - 0.612471
    - 0.434874
    mean_a_s:
    - 0.320751
    - 0.320751
    - 0.320751
    mean_sigma: 0.269626
- id: crumpled_128
  stands_in_for: 'CRUMPLED: crumpled paper with near-mirror tape (sigma near 0.004)'
  sample: crumpled
  size: 128
  seed: 0
  generator: paper_repro.simulate.capture.simulate (default Quadrature, Camera)
  store: crumpled_128.zarr
  make: make data SIZE=128
  cli: paper-repro simulate crumpled --size 128 --seed 0 --out data/crumpled_128.zarr
  summary:
    mean_dc:
    - 0.051085
    - 0.050904
    - 0.050459
    mean_window_photo:
    - 0.052363
    - 0.052167
    - 0.051691
    mean_a_d:
    - 0.74633
    - 0.737055
    - 0.715576
    mean_a_s:
    - 0.119694
    - 0.119694
    - 0.119694
    mean_sigma: 0.185621
- id: tile_128
  stands_in_for: 'TILE: moderately specular tile, repeating texture, steep holes'
  sample: tile
  size: 128
  seed: 0
  generator: paper_repro.simulate.capture.simulate (default Quadrature, Camera)
  store: tile_128.zarr
  make: make data SIZE=128
  cli: paper-repro simulate tile --size 128 --seed 0 --out data/tile_128.zarr
  summary:
    mean_dc:
    - 0.171663
    - 0.172229
    - 0.172474
    mean_window_photo:
    - 0.173092
    - 0.173701
    - 0.173968
    mean_a_d:
    - 0.543158
    - 0.571641
    - 0.585743
    mean_a_s:
    - 0.445509
    - 0.445509
    - 0.445509
    mean_sigma: 0.074219
- id: bluebook_128
  stands_in_for: 'BLUEBOOK (Fig. 8): worn laminated book cover, laptop screen'
  sample: bluebook
  size: 128
  seed: 0
  generator: paper_repro.simulate.capture.simulate (default Quadrature, Camera)
  store: bluebook_128.zarr
  make: make data SIZE=128
  cli: paper-repro simulate bluebook --size 128 --seed 0 --out data/bluebook_128.zarr
  summary:
    mean_dc:
    - 0.441001
    - 0.441913
    - 0.44511
    mean_window_photo:
    - 0.443847
    - 0.444872
    - 0.448473
    mean_a_d:
    - 0.133213
    - 0.205956
    - 0.462091
    mean_a_s:
    - 0.899966
    - 0.899966
    - 0.899966
    mean_sigma: 0.017675
- id: brushed_128
  stands_in_for: 'failure case of Fig. 11: anisotropic brushed metal'
  sample: brushed
  size: 128
  seed: 0
  generator: paper_repro.simulate.capture.simulate (default Quadrature, Camera)
  store: brushed_128.zarr
  make: make data SIZE=128
  cli: paper-repro simulate brushed --size 128 --seed 0 --out data/brushed_128.zarr
  summary:
    mean_dc:
    - 0.354915
    - 0.335216
    - 0.315473
    mean_window_photo:
    - 0.3562
    - 0.336431
    - 0.316619
    mean_a_d:
    - 0.02
    - 0.02
    - 0.02
    mean_a_s:
    - 0.899966
    - 0.85003
    - 0.800031
    mean_sigma: 0.03
- id: towel_128
  stands_in_for: 'failure case of Fig. 11: towel with self-shadowing'
  sample: towel
  size: 128
  seed: 0
  generator: paper_repro.simulate.capture.simulate (default Quadrature, Camera)
  store: towel_128.zarr
  make: make data SIZE=128
  cli: paper-repro simulate towel --size 128 --seed 0 --out data/towel_128.zarr
  summary:
    mean_dc:
    - 0.011373
    - 0.008936
    - 0.008122
    mean_window_photo:
    - 0.012275
    - 0.009644
    - 0.008767
    mean_a_d:
    - 0.596053
    - 0.468328
    - 0.425753
    mean_a_s:
    - 0.0
    - 0.0
    - 0.0
    mean_sigma: 0.3
