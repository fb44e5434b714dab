# Synthetic pilot profiles (SPEC 4). GENERATED: do not edit by hand.
# Regenerate with: trustfly-pilot-profiles > services/operator/config/pilots.yaml
# (generatePilotProfiles(15, 20250876)); a unit test checks this file equals the generator's output.
# Units are in the key names. trust.* are the pilot's own MPD parameters (eqs. 5-8, 19)
# drawn around Table 2: trust_initial = alpha_h^C, performance_factor = alpha_h^P,
# rate_increase = alpha_h^+, rate_decrease = alpha_h^-.
generator_seed: 20250876
pilots:
  - id: 1
    seed: 139201513
    reaction_time_s: 0.3736
    cruise_speed_mps: 1.9396
    cautious_speed_mps: 0.8905
    heading_tolerance_rad: 0.1969
    turn_gain_per_s: 0.9851
    turn_lead_s: 0.3877
    clearance_tolerance_m: 0.6451
    time_to_contact_tolerance_s: 2.0295
    stall_window_s: 2.7420
    stall_progress_fraction: 0.3339
    altitude_target_m: 1.1576
    altitude_tolerance_m: 0.3576
    tree_noise_per_m: 0.0222
    heading_noise_rad: 0.0295
    stick_noise_fraction: 0.0444
    dead_band:
      forward_mps: 0.1131
      yaw_rate_radps: 0.0761
      vertical_mps: 0.0610
    trust:
      trust_initial: 0.4379
      performance_factor: 0.9238
      rate_increase: 0.0754
      rate_decrease: 0.4524
  - id: 2
    seed: 1004666807
    reaction_time_s: 0.2764
    cruise_speed_mps: 1.7671
    cautious_speed_mps: 0.9494
    heading_tolerance_rad: 0.0811
    turn_gain_per_s: 1.2482
    turn_lead_s: 0.2891
    clearance_tolerance_m: 0.8788
    time_to_contact_tolerance_s: 1.9892
    stall_window_s: 2.7961
    stall_progress_fraction: 0.4807
    altitude_target_m: 1.1769
    altitude_tolerance_m: 0.2891
    tree_noise_per_m: 0.0452
    heading_noise_rad: 0.0214
    stick_noise_fraction: 0.0602
    dead_band:
      forward_mps: 0.1035
      yaw_rate_radps: 0.0466
      vertical_mps: 0.0624
    trust:
      trust_initial: 0.5513
      performance_factor: 0.9239
      rate_increase: 0.0677
      rate_decrease: 0.4477
  - id: 3
    seed: 862274817
    reaction_time_s: 0.2411
    cruise_speed_mps: 1.8453
    cautious_speed_mps: 0.9138
    heading_tolerance_rad: 0.0828
    turn_gain_per_s: 1.3316
    turn_lead_s: 0.4560
    clearance_tolerance_m: 0.7630
    time_to_contact_tolerance_s: 1.4482
    stall_window_s: 2.8510
    stall_progress_fraction: 0.4062
    altitude_target_m: 0.9159
    altitude_tolerance_m: 0.3202
    tree_noise_per_m: 0.0591
    heading_noise_rad: 0.0264
    stick_noise_fraction: 0.0660
    dead_band:
      forward_mps: 0.1380
      yaw_rate_radps: 0.0685
      vertical_mps: 0.0923
    trust:
      trust_initial: 0.5560
      performance_factor: 0.8753
      rate_increase: 0.1013
      rate_decrease: 0.4241
  - id: 4
    seed: 768952915
    reaction_time_s: 0.3003
    cruise_speed_mps: 1.7322
    cautious_speed_mps: 0.8245
    heading_tolerance_rad: 0.1426
    turn_gain_per_s: 1.4377
    turn_lead_s: 0.5056
    clearance_tolerance_m: 0.8520
    time_to_contact_tolerance_s: 1.3607
    stall_window_s: 3.0804
    stall_progress_fraction: 0.4847
    altitude_target_m: 0.9405
    altitude_tolerance_m: 0.2693
    tree_noise_per_m: 0.0587
    heading_noise_rad: 0.0217
    stick_noise_fraction: 0.0685
    dead_band:
      forward_mps: 0.1410
      yaw_rate_radps: 0.0444
      vertical_mps: 0.0517
    trust:
      trust_initial: 0.4379
      performance_factor: 0.8908
      rate_increase: 0.0958
      rate_decrease: 0.3000
  - id: 5
    seed: 238398325
    reaction_time_s: 0.4837
    cruise_speed_mps: 1.8846
    cautious_speed_mps: 0.8751
    heading_tolerance_rad: 0.1889
    turn_gain_per_s: 0.8046
    turn_lead_s: 0.2210
    clearance_tolerance_m: 0.8431
    time_to_contact_tolerance_s: 2.0975
    stall_window_s: 3.7886
    stall_progress_fraction: 0.4202
    altitude_target_m: 1.0163
    altitude_tolerance_m: 0.3424
    tree_noise_per_m: 0.0431
    heading_noise_rad: 0.0269
    stick_noise_fraction: 0.0472
    dead_band:
      forward_mps: 0.0921
      yaw_rate_radps: 0.0667
      vertical_mps: 0.0624
    trust:
      trust_initial: 0.5319
      performance_factor: 0.9029
      rate_increase: 0.0697
      rate_decrease: 0.4003
  - id: 6
    seed: 101384519
    reaction_time_s: 0.3626
    cruise_speed_mps: 1.7953
    cautious_speed_mps: 0.6285
    heading_tolerance_rad: 0.1954
    turn_gain_per_s: 0.8195
    turn_lead_s: 0.4977
    clearance_tolerance_m: 0.7130
    time_to_contact_tolerance_s: 2.0524
    stall_window_s: 2.8906
    stall_progress_fraction: 0.3524
    altitude_target_m: 1.0184
    altitude_tolerance_m: 0.2851
    tree_noise_per_m: 0.0570
    heading_noise_rad: 0.0236
    stick_noise_fraction: 0.0671
    dead_band:
      forward_mps: 0.0964
      yaw_rate_radps: 0.0472
      vertical_mps: 0.0668
    trust:
      trust_initial: 0.5258
      performance_factor: 0.9373
      rate_increase: 0.0694
      rate_decrease: 0.4108
  - id: 7
    seed: 10008836
    reaction_time_s: 0.4909
    cruise_speed_mps: 1.7912
    cautious_speed_mps: 0.8559
    heading_tolerance_rad: 0.0955
    turn_gain_per_s: 1.1855
    turn_lead_s: 0.4703
    clearance_tolerance_m: 0.8312
    time_to_contact_tolerance_s: 1.4354
    stall_window_s: 3.6320
    stall_progress_fraction: 0.3504
    altitude_target_m: 1.0801
    altitude_tolerance_m: 0.2517
    tree_noise_per_m: 0.0447
    heading_noise_rad: 0.0291
    stick_noise_fraction: 0.0332
    dead_band:
      forward_mps: 0.1263
      yaw_rate_radps: 0.0595
      vertical_mps: 0.0507
    trust:
      trust_initial: 0.4969
      performance_factor: 0.9474
      rate_increase: 0.1104
      rate_decrease: 0.4602
  - id: 8
    seed: 1007568401
    reaction_time_s: 0.2776
    cruise_speed_mps: 1.9175
    cautious_speed_mps: 0.7798
    heading_tolerance_rad: 0.1644
    turn_gain_per_s: 1.5774
    turn_lead_s: 0.4354
    clearance_tolerance_m: 0.7911
    time_to_contact_tolerance_s: 1.7637
    stall_window_s: 3.5829
    stall_progress_fraction: 0.3677
    altitude_target_m: 1.0542
    altitude_tolerance_m: 0.2570
    tree_noise_per_m: 0.0508
    heading_noise_rad: 0.0194
    stick_noise_fraction: 0.0475
    dead_band:
      forward_mps: 0.1182
      yaw_rate_radps: 0.0447
      vertical_mps: 0.0838
    trust:
      trust_initial: 0.5185
      performance_factor: 0.9350
      rate_increase: 0.1041
      rate_decrease: 0.3416
  - id: 9
    seed: 934069168
    reaction_time_s: 0.4017
    cruise_speed_mps: 1.8501
    cautious_speed_mps: 0.8400
    heading_tolerance_rad: 0.1490
    turn_gain_per_s: 0.9800
    turn_lead_s: 0.4532
    clearance_tolerance_m: 0.7969
    time_to_contact_tolerance_s: 2.0473
    stall_window_s: 2.6446
    stall_progress_fraction: 0.4409
    altitude_target_m: 0.9325
    altitude_tolerance_m: 0.3347
    tree_noise_per_m: 0.0468
    heading_noise_rad: 0.0139
    stick_noise_fraction: 0.0313
    dead_band:
      forward_mps: 0.0873
      yaw_rate_radps: 0.0574
      vertical_mps: 0.0807
    trust:
      trust_initial: 0.4576
      performance_factor: 0.8850
      rate_increase: 0.0953
      rate_decrease: 0.3960
  - id: 10
    seed: 828400924
    reaction_time_s: 0.4567
    cruise_speed_mps: 1.8373
    cautious_speed_mps: 0.9266
    heading_tolerance_rad: 0.1211
    turn_gain_per_s: 1.4592
    turn_lead_s: 0.5891
    clearance_tolerance_m: 0.8295
    time_to_contact_tolerance_s: 2.0227
    stall_window_s: 3.5658
    stall_progress_fraction: 0.4231
    altitude_target_m: 1.1279
    altitude_tolerance_m: 0.3613
    tree_noise_per_m: 0.0500
    heading_noise_rad: 0.0158
    stick_noise_fraction: 0.0633
    dead_band:
      forward_mps: 0.1409
      yaw_rate_radps: 0.0744
      vertical_mps: 0.0875
    trust:
      trust_initial: 0.5664
      performance_factor: 0.8766
      rate_increase: 0.0857
      rate_decrease: 0.3898
  - id: 11
    seed: 496461133
    reaction_time_s: 0.2322
    cruise_speed_mps: 1.7553
    cautious_speed_mps: 0.8558
    heading_tolerance_rad: 0.0821
    turn_gain_per_s: 1.5031
    turn_lead_s: 0.3093
    clearance_tolerance_m: 0.7352
    time_to_contact_tolerance_s: 1.6309
    stall_window_s: 3.9307
    stall_progress_fraction: 0.4420
    altitude_target_m: 1.0077
    altitude_tolerance_m: 0.3084
    tree_noise_per_m: 0.0309
    heading_noise_rad: 0.0254
    stick_noise_fraction: 0.0430
    dead_band:
      forward_mps: 0.0944
      yaw_rate_radps: 0.0642
      vertical_mps: 0.0823
    trust:
      trust_initial: 0.4985
      performance_factor: 0.9549
      rate_increase: 0.0913
      rate_decrease: 0.3735
  - id: 12
    seed: 884586558
    reaction_time_s: 0.2731
    cruise_speed_mps: 1.9864
    cautious_speed_mps: 0.9789
    heading_tolerance_rad: 0.1258
    turn_gain_per_s: 1.0038
    turn_lead_s: 0.3758
    clearance_tolerance_m: 0.7445
    time_to_contact_tolerance_s: 1.9223
    stall_window_s: 3.7443
    stall_progress_fraction: 0.3774
    altitude_target_m: 0.9533
    altitude_tolerance_m: 0.2803
    tree_noise_per_m: 0.0283
    heading_noise_rad: 0.0106
    stick_noise_fraction: 0.0796
    dead_band:
      forward_mps: 0.0949
      yaw_rate_radps: 0.0467
      vertical_mps: 0.0575
    trust:
      trust_initial: 0.6007
      performance_factor: 0.9013
      rate_increase: 0.0530
      rate_decrease: 0.4417
  - id: 13
    seed: 614161174
    reaction_time_s: 0.3128
    cruise_speed_mps: 1.7644
    cautious_speed_mps: 0.9273
    heading_tolerance_rad: 0.1693
    turn_gain_per_s: 0.8033
    turn_lead_s: 0.3292
    clearance_tolerance_m: 0.8395
    time_to_contact_tolerance_s: 1.3845
    stall_window_s: 2.5819
    stall_progress_fraction: 0.4500
    altitude_target_m: 0.9738
    altitude_tolerance_m: 0.3280
    tree_noise_per_m: 0.0256
    heading_noise_rad: 0.0285
    stick_noise_fraction: 0.0592
    dead_band:
      forward_mps: 0.1106
      yaw_rate_radps: 0.0457
      vertical_mps: 0.0980
    trust:
      trust_initial: 0.5268
      performance_factor: 0.9242
      rate_increase: 0.1076
      rate_decrease: 0.3000
  - id: 14
    seed: 969127283
    reaction_time_s: 0.2187
    cruise_speed_mps: 1.8883
    cautious_speed_mps: 0.6425
    heading_tolerance_rad: 0.1497
    turn_gain_per_s: 0.9990
    turn_lead_s: 0.3813
    clearance_tolerance_m: 0.7381
    time_to_contact_tolerance_s: 2.0297
    stall_window_s: 3.0856
    stall_progress_fraction: 0.4982
    altitude_target_m: 1.0181
    altitude_tolerance_m: 0.3328
    tree_noise_per_m: 0.0498
    heading_noise_rad: 0.0221
    stick_noise_fraction: 0.0779
    dead_band:
      forward_mps: 0.1384
      yaw_rate_radps: 0.0678
      vertical_mps: 0.0625
    trust:
      trust_initial: 0.4621
      performance_factor: 0.8746
      rate_increase: 0.0878
      rate_decrease: 0.3962
  - id: 15
    seed: 408828930
    reaction_time_s: 0.4221
    cruise_speed_mps: 1.7975
    cautious_speed_mps: 0.7852
    heading_tolerance_rad: 0.0916
    turn_gain_per_s: 1.3823
    turn_lead_s: 0.2199
    clearance_tolerance_m: 0.6308
    time_to_contact_tolerance_s: 2.1568
    stall_window_s: 2.9796
    stall_progress_fraction: 0.4741
    altitude_target_m: 1.1467
    altitude_tolerance_m: 0.3271
    tree_noise_per_m: 0.0535
    heading_noise_rad: 0.0248
    stick_noise_fraction: 0.0398
    dead_band:
      forward_mps: 0.1318
      yaw_rate_radps: 0.0508
      vertical_mps: 0.0729
    trust:
      trust_initial: 0.5455
      performance_factor: 0.9559
      rate_increase: 0.1190
      rate_decrease: 0.4574
