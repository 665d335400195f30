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
    - 0.016056
    - 0.016064
    - 0.016064
    mean_window_photo:
    - 0.017275
    - 0.01728
    - 0.017282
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
    - 0.072386
    - 0.074505
    - 0.070786
    mean_window_photo:
    - 0.073557
    - 0.075613
    - 0.071783
    mean_a_d:
    - 0.639537
    - 0.591365
    - 0.523358
    mean_a_s:
    - 0.153734
    - 0.163161
    - 0.156092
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
    - 0.361421
    - 0.354347
    - 0.353081
    mean_window_photo:
    - 0.363515
    - 0.355897
    - 0.354539
    mean_a_d:
    - 0.6325
    - 0.275865
    - 0.213606
    mean_a_s:
    - 0.799877
    - 0.799877
    - 0.799877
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
    - 0.048414
    - 0.049693
    - 0.046144
    mean_window_photo:
    - 0.049495
    - 0.050869
    - 0.047051
    mean_a_d:
    - 0.549232
    - 0.612527
    - 0.434942
    mean_a_s:
    - 0.320725
    - 0.320725
    - 0.320725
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
    - 0.051079
    - 0.050907
    - 0.050473
    mean_window_photo:
    - 0.052358
    - 0.05217
    - 0.051706
    mean_a_d:
    - 0.746342
    - 0.737215
    - 0.715585
    mean_a_s:
    - 0.119714
    - 0.119714
    - 0.119714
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
    - 0.171661
    - 0.172242
    - 0.172528
    mean_window_photo:
    - 0.173091
    - 0.173713
    - 0.174023
    mean_a_d:
    - 0.543175
    - 0.571647
    - 0.585738
    mean_a_s:
    - 0.445501
    - 0.445501
    - 0.445501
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
    - 0.440963
    - 0.441909
    - 0.445168
    mean_window_photo:
    - 0.44381
    - 0.444868
    - 0.448531
    mean_a_d:
    - 0.133212
    - 0.205944
    - 0.462121
    mean_a_s:
    - 0.900135
    - 0.900135
    - 0.900135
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
    - 0.354896
    - 0.335222
    - 0.315535
    mean_window_photo:
    - 0.356182
    - 0.336436
    - 0.31668
    mean_a_d:
    - 0.019999
    - 0.019999
    - 0.019999
    mean_a_s:
    - 0.900135
    - 0.84988
    - 0.799877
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
    - 0.011725
    - 0.009218
    - 0.00838
    mean_window_photo:
    - 0.012631
    - 0.009928
    - 0.009027
    mean_a_d:
    - 0.596054
    - 0.468327
    - 0.425753
    mean_a_s:
    - 0.0
    - 0.0
    - 0.0
    mean_sigma: 0.3
