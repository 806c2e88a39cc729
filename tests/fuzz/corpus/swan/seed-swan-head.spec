SWAN   1                                Swan standard spectral file, version
$   Data produced by SWAN version 41.45
$   Project: fixture ;  run number: 01
TIME                                    time-dependent data
     1                                  time coding option
LONLAT                                  locations in spherical coordinates
     2                                  number of locations
   -53.200000    47.100000  P1
   -53.000000    47.300000  P2
AFREQ                                   absolute frequencies in Hz
    14                                  number of frequencies
    0.0525
    0.0675
    0.0825
    0.1000
    0.1300
    0.1600
    0.1900
    0.2200
    0.2500
    0.2800
    0.3100
    0.3400
    0.3850
    0.4450
NDIR                                    spectral nautical directions in degr
    24                                  number of directions
      0.0000
     15.0000
     30.0000
     45.0000
     60.0000
     75.0000
     90.0000
    105.0000
    120.0000
    135.0000
    150.0000
    165.0000
    180.0000
    195.0000
    210.0000
    225.0000
    240.0000
    255.0000
    270.0000
    285.0000
    300.0000
    315.0000
    330.0000
    345.0000
QUANT
     1                                  number of quantities in table
VaDens                                  variance densities in m2/Hz/degr
m2/Hz/degr                              unit
   -0.9900E+02                          exception value
20180101.000000                         date and time
FACTOR
    4.17678452E-07
     1     0     0     0     0     0     0     0     1     6    25    80   192   367   573   744   811   744   573   367   192    80    25     6
