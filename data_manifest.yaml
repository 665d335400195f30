# Datasets of paper-repro: what each stands in for, how it is generated, and the statistics that
# `paper-repro data verify` checks (rounded means of the DC spectrum, the window photo and the
# ground truth; a content signature of every variable and a digest of the attributes, so that any
# edit of a store is caught and named). Generate them with `make data SIZE=128` (or the `cli` line of each entry); after a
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
    - 0.016063
    - 0.016063
    - 0.016061
    mean_window_photo:
    - 0.017281
    - 0.017281
    - 0.01728
    mean_a_d:
    - 0.800116
    - 0.800116
    - 0.800116
    mean_a_s:
    - 0.0
    - 0.0
    - 0.0
    mean_sigma: 0.3
    attributes: eb5a17973e6510f8
    signatures:
      a_d:
      - 0.8001157565
      - 0.8001157565
      - -0.0001904946948
      a_s:
      - 0.0
      - 0.0
      - 0.0
      aniso:
      - 1.0
      - 1.0
      - -0.000244140625
      calibration:
      - 0.1091380984
      - 0.1091380984
      - -4.057419695e-05
      clipped:
      - 0.0
      - 0.0
      - 0.0
      gamma:
      - 1.5
      - 1.5
      - -0.0003662109375
      height:
      - 0.0
      - 0.0
      - 0.0
      normal:
      - 0.3333333333
      - 0.3333333333
      - -8.138020833e-05
      phi:
      - 0.0
      - 0.0
      - 0.0
      photos:
      - 0.006366177499
      - 0.006366177499
      - -4.366066976e-08
      relight:
      - 0.004746673307
      - 0.004746673307
      - 9.257138661e-09
      sigma:
      - 0.3000000119
      - 0.3000000119
      - -7.324219041e-05
      spectrum:
      - 0.0009522473927
      - 0.001114446485
      - 1.313377802e-07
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
    - 0.010154
    - 0.010154
    - 0.010152
    mean_window_photo:
    - 0.01141
    - 0.011409
    - 0.011408
    mean_a_d:
    - 0.800116
    - 0.800116
    - 0.800116
    mean_a_s:
    - 0.0
    - 0.0
    - 0.0
    mean_sigma: 0.3
    attributes: 1c40bb785f8ab90c
    signatures:
      a_d:
      - 0.8001157565
      - 0.8001157565
      - -0.0001904946948
      a_s:
      - 0.0
      - 0.0
      - 0.0
      aniso:
      - 1.0
      - 1.0
      - -0.000244140625
      calibration:
      - 0.1301528486
      - 0.1301528486
      - -0.0004184950824
      clipped:
      - 0.0
      - 0.0
      - 0.0
      gamma:
      - 1.5
      - 1.5
      - -0.0003662109375
      height:
      - 0.0
      - 0.0
      - 0.0
      normal:
      - 0.3333333333
      - 0.3333333333
      - -8.138020833e-05
      phi:
      - 0.0
      - 0.0
      - 0.0
      photos:
      - 0.004510090705
      - 0.004510090705
      - -3.24581425e-08
      relight:
      - 0.003495447452
      - 0.003495447452
      - 1.052313713e-08
      sigma:
      - 0.3000000119
      - 0.3000000119
      - -7.324219041e-05
      spectrum:
      - 0.0006056933083
      - 0.0007074302343
      - 8.89997159e-08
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
    - 0.07238
    - 0.074487
    - 0.070758
    mean_window_photo:
    - 0.07355
    - 0.075596
    - 0.071754
    mean_a_d:
    - 0.639556
    - 0.591398
    - 0.523268
    mean_a_s:
    - 0.153719
    - 0.163143
    - 0.156075
    mean_sigma: 0.180723
    attributes: cb67d90fee92ffdc
    signatures:
      a_d:
      - 0.5847351067
      - 0.5847351067
      - -0.0006875923491
      a_s:
      - 0.1576445756
      - 0.1576445756
      - 0.0005562168002
      aniso:
      - 1.0
      - 1.0
      - -0.000244140625
      calibration:
      - 0.1091380984
      - 0.1091380984
      - -4.057419695e-05
      clipped:
      - 0.0
      - 0.0
      - 0.0
      gamma:
      - 1.287506068
      - 1.287506068
      - -0.0003601073695
      height:
      - 0.008285776461
      - 0.008508540207
      - 3.069195636e-06
      normal:
      - 0.3304632972
      - 0.3489676142
      - -7.429284377e-05
      phi:
      - 0.0
      - 0.0
      - 0.0
      photos:
      - 0.02425064838
      - 0.02425064838
      - 2.92485057e-05
      relight:
      - 0.01529693433
      - 0.01529693433
      - 0.0001737604057
      sigma:
      - 0.1807232307
      - 0.1807232307
      - -0.0002987134505
      spectrum:
      - 0.00912166972
      - 0.02852420629
      - -1.811517465e-05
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
    - 0.361433
    - 0.354337
    - 0.353062
    mean_window_photo:
    - 0.363527
    - 0.35589
    - 0.354519
    mean_a_d:
    - 0.632458
    - 0.275795
    - 0.213602
    mean_a_s:
    - 0.800031
    - 0.800031
    - 0.800031
    mean_sigma: 0.025759
    attributes: cd063c9fccb156b2
    signatures:
      a_d:
      - 0.3739546756
      - 0.3739546756
      - -0.0002266038255
      a_s:
      - 0.8000000119
      - 0.8000000119
      - -0.0001953125029
      aniso:
      - 1.0
      - 1.0
      - -0.000244140625
      calibration:
      - 0.1091380984
      - 0.1091380984
      - -4.057419695e-05
      clipped:
      - 0.0
      - 0.0
      - 0.0
      gamma:
      - 2.5
      - 2.5
      - -0.0006103515625
      height:
      - 8.362494285e-05
      - 0.0002993407577
      - 3.686612663e-06
      normal:
      - 0.3331588304
      - 0.3399177533
      - -0.000101898677
      phi:
      - 0.0
      - 0.0
      - 0.0
      photos:
      - 0.1158631359
      - 0.1158631359
      - -5.931873659e-06
      relight:
      - 0.05240397286
      - 0.05240397286
      - -6.778858922e-05
      sigma:
      - 0.02575928826
      - 0.02575928826
      - 3.202634264e-05
      spectrum:
      - 0.03225080523
      - 0.138013698
      - 2.002092805e-05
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
    - 0.048428
    - 0.049699
    - 0.046142
    mean_window_photo:
    - 0.049508
    - 0.050876
    - 0.047048
    mean_a_d:
    - 0.549315
    - 0.612471
    - 0.434874
    mean_a_s:
    - 0.320751
    - 0.320751
    - 0.320751
    mean_sigma: 0.269626
    attributes: 4e5c265647fbfe41
    signatures:
      a_d:
      - 0.5322136288
      - 0.5322136288
      - -0.0001599748154
      a_s:
      - 0.3207486635
      - 0.3207486635
      - 0.0003169361535
      aniso:
      - 1.0
      - 1.0
      - -0.000244140625
      calibration:
      - 0.1091380984
      - 0.1091380984
      - -4.057419695e-05
      clipped:
      - 0.0
      - 0.0
      - 0.0
      gamma:
      - 1.5
      - 1.5
      - -0.0003662109375
      height:
      - -9.028936912e-05
      - 0.0003310021761
      - -3.219308337e-07
      normal:
      - 0.3330561554
      - 0.3387608684
      - -0.000286650414
      phi:
      - 0.0
      - 0.0
      - 0.0
      photos:
      - 0.01645630532
      - 0.01645630532
      - 3.539071268e-06
      relight:
      - 0.01162578329
      - 0.01162578329
      - -0.0001388309648
      sigma:
      - 0.2696256741
      - 0.2696256741
      - -0.0002634485455
      spectrum:
      - 0.003946699011
      - 0.004964489495
      - -8.0114045e-06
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
    - 0.050901
    - 0.050469
    mean_window_photo:
    - 0.052364
    - 0.052166
    - 0.051701
    mean_a_d:
    - 0.74633
    - 0.737055
    - 0.715576
    mean_a_s:
    - 0.119694
    - 0.119694
    - 0.119694
    mean_sigma: 0.185621
    attributes: 2adb5ffff14ed5ac
    signatures:
      a_d:
      - 0.7329984656
      - 0.7329984656
      - -0.0001859537806
      a_s:
      - 0.1196960456
      - 0.1196960456
      - 0.0001037597654
      aniso:
      - 1.0
      - 1.0
      - -0.000244140625
      calibration:
      - 0.1091380984
      - 0.1091380984
      - -4.057419695e-05
      clipped:
      - 0.0
      - 0.0
      - 0.0
      gamma:
      - 1.377990702
      - 1.377990702
      - -0.0003784179571
      height:
      - 0.005471745206
      - 0.008237951427
      - 8.98623589e-06
      normal:
      - 0.3324981634
      - 0.3592632219
      - -0.0001410271975
      phi:
      - 0.0
      - 0.0
      - 0.0
      photos:
      - 0.01752505933
      - 0.01752505933
      - 2.806497982e-06
      relight:
      - 0.01162947129
      - 0.01162947129
      - 3.038676414e-05
      sigma:
      - 0.1856206082
      - 0.1856206082
      - -7.275390732e-05
      spectrum:
      - 0.006575869231
      - 0.01824788175
      - -7.940589321e-05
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
    - 0.171662
    - 0.17223
    - 0.172506
    mean_window_photo:
    - 0.173092
    - 0.173703
    - 0.174
    mean_a_d:
    - 0.543158
    - 0.571641
    - 0.585743
    mean_a_s:
    - 0.445509
    - 0.445509
    - 0.445509
    mean_sigma: 0.074219
    attributes: 0262f7581ffad1e0
    signatures:
      a_d:
      - 0.5668489595
      - 0.5668489595
      - 0.0002326194663
      a_s:
      - 0.4455078126
      - 0.4455078126
      - -0.0002319335936
      aniso:
      - 1.0
      - 1.0
      - -0.000244140625
      calibration:
      - 0.1091380984
      - 0.1091380984
      - -4.057419695e-05
      clipped:
      - 0.0
      - 0.0
      - 0.0
      gamma:
      - 1.600000024
      - 1.600000024
      - -0.0003906250058
      height:
      - -0.0003775855901
      - 0.0003775855901
      - 4.314000148e-06
      normal:
      - 0.3321629326
      - 0.3448984218
      - -0.0002758776004
      phi:
      - 0.0
      - 0.0
      - 0.0
      photos:
      - 0.05660303173
      - 0.05660303173
      - -6.263133758e-06
      relight:
      - 0.027990944
      - 0.027990944
      - 8.026822469e-05
      sigma:
      - 0.07421875065
      - 0.07421875065
      - 3.662109339e-05
      spectrum:
      - 0.01554134087
      - 0.03531287955
      - -5.17800515e-07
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
    - 0.440984
    - 0.441906
    - 0.44515
    mean_window_photo:
    - 0.443831
    - 0.444867
    - 0.448513
    mean_a_d:
    - 0.133213
    - 0.205956
    - 0.462091
    mean_a_s:
    - 0.899966
    - 0.899966
    - 0.899966
    mean_sigma: 0.017675
    attributes: bb7a9987b98f79cc
    signatures:
      a_d:
      - 0.267088772
      - 0.267088772
      - -0.0001092056788
      a_s:
      - 0.8999999762
      - 0.8999999762
      - -0.0002197265567
      aniso:
      - 1.0
      - 1.0
      - -0.000244140625
      calibration:
      - 0.1301528486
      - 0.1301528486
      - -0.0004184950824
      clipped:
      - 0.0
      - 0.0
      - 0.0
      gamma:
      - 1.799999952
      - 1.799999952
      - -0.0004394531134
      height:
      - -0.0001212467235
      - 0.0001897431696
      - 4.840031671e-06
      normal:
      - 0.3331918441
      - 0.3375763041
      - -6.449105872e-05
      phi:
      - 0.0
      - 0.0
      - 0.0
      photos:
      - 0.144872425
      - 0.144872425
      - -1.345219813e-05
      relight:
      - 0.06871038452
      - 0.06871038452
      - 0.0002451278768
      sigma:
      - 0.01767533243
      - 0.01767533243
      - -1.579313493e-05
      spectrum:
      - 0.04131535528
      - 0.1698294897
      - -4.625006342e-05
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
    - 0.354909
    - 0.335214
    - 0.315512
    mean_window_photo:
    - 0.356194
    - 0.33643
    - 0.316659
    mean_a_d:
    - 0.02
    - 0.02
    - 0.02
    mean_a_s:
    - 0.899966
    - 0.85003
    - 0.800031
    mean_sigma: 0.03
    attributes: 7ec3ea30df169d1a
    signatures:
      a_d:
      - 0.01999999955
      - 0.01999999955
      - -4.882812391e-06
      a_s:
      - 0.850000004
      - 0.850000004
      - -0.0002075195322
      aniso:
      - 4.0
      - 4.0
      - -0.0009765625
      calibration:
      - 0.1091380984
      - 0.1091380984
      - -4.057419695e-05
      clipped:
      - 0.0
      - 0.0
      - 0.0
      gamma:
      - 1.200000048
      - 1.200000048
      - -0.0002929687616
      height:
      - 4.224015769e-06
      - 5.837148803e-05
      - -2.068344042e-08
      normal:
      - 0.3332847758
      - 0.3348571293
      - -8.152523594e-05
      phi:
      - 0.0
      - 0.0
      - 0.0
      photos:
      - 0.1085811373
      - 0.1085811373
      - -9.101012527e-07
      relight:
      - 0.0472388646
      - 0.0472388646
      - 3.581694421e-06
      sigma:
      - 0.02999999933
      - 0.02999999933
      - -7.324218586e-06
      spectrum:
      - 0.03050623542
      - 0.0710386657
      - 5.707433414e-07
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
    attributes: d3113d141440faef
    signatures:
      a_d:
      - 0.4967113858
      - 0.4967113858
      - -6.571091277e-05
      a_s:
      - 0.0
      - 0.0
      - 0.0
      aniso:
      - 1.0
      - 1.0
      - -0.000244140625
      calibration:
      - 0.1091380984
      - 0.1091380984
      - -4.057419695e-05
      clipped:
      - 0.0
      - 0.0
      - 0.0
      gamma:
      - 1.5
      - 1.5
      - -0.0003662109375
      height:
      - 0.0002006976932
      - 0.004242865233
      - 1.264964285e-05
      normal:
      - 0.317058743
      - 0.4345957768
      - 0.0007250900961
      phi:
      - 0.0
      - 0.0
      - 0.0
      photos:
      - 0.003788978003
      - 0.003788978003
      - -6.712113557e-08
      relight:
      - 0.002834970091
      - 0.002834970091
      - 1.86743019e-06
      sigma:
      - 0.3000000119
      - 0.3000000119
      - -7.324219041e-05
      spectrum:
      - 0.0005617531558
      - 0.0006677626031
      - -3.026372182e-08
- id: satin_128
  stands_in_for: 'material outside the model''s family: satin paint/fabric, a weak wide GGX lobe (Schlick) over a two-coloured
    woven diffuse base'
  sample: satin
  size: 128
  seed: 0
  generator: paper_repro.simulate.capture.simulate (default Quadrature, Camera)
  store: satin_128.zarr
  make: make data SIZE=128
  cli: paper-repro simulate satin --size 128 --seed 0 --out data/satin_128.zarr
  summary:
    mean_dc:
    - 0.012515
    - 0.008251
    - 0.010497
    mean_window_photo:
    - 0.013234
    - 0.008648
    - 0.011064
    mean_a_d:
    - 0.454301
    - 0.241865
    - 0.353846
    mean_a_s:
    - 0.050625
    - 0.050625
    - 0.050625
    mean_sigma: 0.245277
    attributes: 6b6f41790d91cf5f
    signatures:
      a_d:
      - 0.3500000047
      - 0.3500000047
      - -8.544922518e-05
      a_s:
      - 0.05062519798
      - 0.05062519798
      - -3.329288859e-05
      aniso:
      - 1.0
      - 1.0
      - -0.000244140625
      calibration:
      - 0.1091380984
      - 0.1091380984
      - -4.057419695e-05
      clipped:
      - 0.0
      - 0.0
      - 0.0
      gamma:
      - 1.149999976
      - 1.149999976
      - -0.0002807617129
      height:
      - 0.0008993872406
      - 0.0009146127507
      - -2.963645436e-06
      normal:
      - 0.3332041625
      - 0.3424524275
      - -1.803802091e-06
      phi:
      - 0.0
      - 0.0
      - 0.0
      photos:
      - 0.003900615368
      - 0.003900615368
      - -6.668237572e-08
      relight:
      - 0.002896938067
      - 0.002896938067
      - 5.044325587e-07
      sigma:
      - 0.245276884
      - 0.245276884
      - -7.095959973e-05
      spectrum:
      - 0.000647127597
      - 0.000762497568
      - 1.476471474e-07
- id: plastic_128
  stands_in_for: 'material outside the model''s family: moulded plastic, exact dielectric Fresnel (IOR 1.5, a_s = 0.04), GGX
    alpha 0.05-0.15, coloured diffuse'
  sample: plastic
  size: 128
  seed: 0
  generator: paper_repro.simulate.capture.simulate (default Quadrature, Camera)
  store: plastic_128.zarr
  make: make data SIZE=128
  cli: paper-repro simulate plastic --size 128 --seed 0 --out data/plastic_128.zarr
  summary:
    mean_dc:
    - 0.024467
    - 0.017
    - 0.017635
    mean_window_photo:
    - 0.025275
    - 0.017261
    - 0.017965
    mean_a_d:
    - 0.489983
    - 0.132329
    - 0.179229
    mean_a_s:
    - 0.039999
    - 0.039999
    - 0.039999
    mean_sigma: 0.061822
    attributes: 22b8492561f6749c
    signatures:
      a_d:
      - 0.2671815969
      - 0.2671815969
      - -0.0001791916191
      a_s:
      - 0.03999999911
      - 0.03999999911
      - -9.765624782e-06
      aniso:
      - 1.0
      - 1.0
      - -0.000244140625
      calibration:
      - 0.1091380984
      - 0.1091380984
      - -4.057419695e-05
      clipped:
      - 0.0
      - 0.0
      - 0.0
      gamma:
      - 1.100000024
      - 1.100000024
      - -0.0002685546933
      height:
      - 0.0001060892624
      - 0.000183635119
      - 6.306796078e-06
      normal:
      - 0.3332156786
      - 0.336681262
      - -0.0003716365134
      phi:
      - 0.0
      - 0.0
      - 0.0
      photos:
      - 0.006777470665
      - 0.006777470665
      - -8.735491917e-08
      relight:
      - 0.003958511898
      - 0.003958511898
      - -3.980032986e-06
      sigma:
      - 0.06182247713
      - 0.06182247713
      - -2.324302613e-05
      spectrum:
      - 0.001688683981
      - 0.003015762279
      - 1.44686049e-07
- id: copper_128
  stands_in_for: 'material outside the model''s family: polished and hammered copper, conductor Fresnel (complex IOR per RGB),
    GGX alpha 0.02-0.06, no diffuse'
  sample: copper
  size: 128
  seed: 0
  generator: paper_repro.simulate.capture.simulate (default Quadrature, Camera)
  store: copper_128.zarr
  make: make data SIZE=128
  cli: paper-repro simulate copper --size 128 --seed 0 --out data/copper_128.zarr
  summary:
    mean_dc:
    - 0.310477
    - 0.202404
    - 0.168196
    mean_window_photo:
    - 0.311605
    - 0.203139
    - 0.168807
    mean_a_d:
    - 0.0
    - 0.0
    - 0.0
    mean_a_s:
    - 0.869717
    - 0.566033
    - 0.466379
    mean_sigma: 0.035708
    attributes: 66dd4ac05243a833
    signatures:
      a_d:
      - 0.0
      - 0.0
      - 0.0
      a_s:
      - 0.6340428017
      - 0.6340428017
      - -0.0001534449524
      aniso:
      - 1.0
      - 1.0
      - -0.000244140625
      calibration:
      - 0.1091380984
      - 0.1091380984
      - -4.057419695e-05
      clipped:
      - 0.0
      - 0.0
      - 0.0
      gamma:
      - 1.100000024
      - 1.100000024
      - -0.0002685546933
      height:
      - -1.705063917e-05
      - 7.408308551e-05
      - -6.567351978e-07
      normal:
      - 0.3333261461
      - 0.3343351915
      - -0.0001042390036
      phi:
      - 0.0
      - 0.0
      - 0.0
      photos:
      - 0.07354182437
      - 0.07354182437
      - 1.266536966e-06
      relight:
      - 0.0345928422
      - 0.0345928422
      - 2.399326561e-05
      sigma:
      - 0.03570752879
      - 0.03570752879
      - -5.436739059e-06
      spectrum:
      - 0.02080278527
      - 0.04951476805
      - -1.030535751e-05
- id: layered_128
  stands_in_for: 'material outside the model''s family: lacquered wood, narrow and wide GGX lobes weighted 0.3/0.7, dielectric
    Fresnel, diffuse grain'
  sample: layered
  size: 128
  seed: 0
  generator: paper_repro.simulate.capture.simulate (default Quadrature, Camera)
  store: layered_128.zarr
  make: make data SIZE=128
  cli: paper-repro simulate layered --size 128 --seed 0 --out data/layered_128.zarr
  summary:
    mean_dc:
    - 0.040352
    - 0.037279
    - 0.034887
    mean_window_photo:
    - 0.041087
    - 0.037781
    - 0.035208
    mean_a_d:
    - 0.382518
    - 0.229511
    - 0.110505
    mean_a_s:
    - 0.150046
    - 0.150046
    - 0.150046
    mean_sigma: 0.151214
    attributes: ff896dd3bfb51296
    signatures:
      a_d:
      - 0.2408447854
      - 0.2408447854
      - -2.418623702e-05
      a_s:
      - 0.1500475466
      - 0.1500475466
      - -3.504616416e-05
      aniso:
      - 1.0
      - 1.0
      - -0.000244140625
      calibration:
      - 0.1091380984
      - 0.1091380984
      - -4.057419695e-05
      clipped:
      - 0.0
      - 0.0
      - 0.0
      gamma:
      - 2.846547897
      - 2.846547897
      - -0.0004404940992
      height:
      - 0.0004451086897
      - 0.0004535436809
      - 5.062953837e-08
      normal:
      - 0.3332812045
      - 0.3390339609
      - -0.000106401375
      phi:
      - 0.0
      - 0.0
      - 0.0
      photos:
      - 0.0125301557
      - 0.0125301557
      - -3.205593904e-08
      relight:
      - 0.007585502124
      - 0.007585502124
      - 9.546237663e-07
      sigma:
      - 0.1512135177
      - 0.1512135177
      - -1.662992508e-05
      spectrum:
      - 0.003153892475
      - 0.006817897434
      - 1.325617829e-06
