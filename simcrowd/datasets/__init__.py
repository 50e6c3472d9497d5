"""What simulated runs become: run folders (io), simulate-and-sense recordings, datasets in
JRDB-Act, ETH/UCY and windows formats, domain randomisation, calibration against real data
and realism statistics.
"""
