# SPDX-License-Identifier: Apache-2.0
"""DBC text for the radars without a public DBC, written from the documented
layouts (../shared/research/PROTOCOLS.md); shared by the Python tests."""

SRR208_DBC = """VERSION ""
BU_: SRR
BO_ 1803 Cluster_Status: 8 SRR
 SG_ NoOfClusters : 0|8@1+ (1,0) [0|255] "" Vector__XXX
 SG_ RollCount : 8|2@1+ (1,0) [0|3] "" Vector__XXX
BO_ 1804 Cluster_1: 8 SRR
 SG_ Cluster_Index : 0|8@1+ (1,0) [0|255] "" Vector__XXX
 SG_ Cluster_RCSValue : 8|8@1+ (0.5,-50) [-50|77.5] "dBm2" Vector__XXX
 SG_ Cluster_Range : 16|8@1+ (0.2,0) [0|51] "m" Vector__XXX
 SG_ Cluster_Azimuth : 24|7@1+ (2,-90) [-90|164] "deg" Vector__XXX
 SG_ Cluster_Vrel : 34|11@0+ (0.05,-35) [-35|67.35] "m/s" Vector__XXX
 SG_ Cluster_RollCount : 38|2@1+ (1,0) [0|3] "" Vector__XXX
"""
