/* SPDX-License-Identifier: Apache-2.0 */
// PCL's HDLGrabber on a pcap file, for bench_velodyne: how long it takes to
// turn every data packet into clouds, and the size of each sweep it fires.
// The grabber paces its replay to the records' timestamps, so the bench
// writes a capture whose records all carry one timestamp: then nothing
// sleeps and the time is PCL's reading and decoding. The C boundary catches
// every exception.
#include <pcl/io/hdl_grabber.h>
#include <pcl/point_types.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace {

struct counts {
	std::atomic<unsigned long> scans{0};
	std::mutex m;
	std::vector<unsigned long> sweeps;
};

} // namespace

extern "C" int bench_pcl_hdl(const char *pcap, unsigned long packets, double *seconds, unsigned long *sweep_sizes,
			     unsigned max_sweeps, unsigned *n_sweeps, char *err, size_t errlen)
{
	try {
		counts c;
		pcl::HDLGrabber g("", pcap);
		std::function<pcl::HDLGrabber::sig_cb_velodyne_hdl_scan_point_cloud_xyzi> scan =
			[&c](const pcl::PointCloud<pcl::PointXYZI>::ConstPtr &, float, float) { c.scans++; };
		std::function<pcl::HDLGrabber::sig_cb_velodyne_hdl_sweep_point_cloud_xyzi> sweep =
			[&c](const pcl::PointCloud<pcl::PointXYZI>::ConstPtr &cloud) {
				std::lock_guard<std::mutex> l(c.m);
				c.sweeps.push_back(cloud->size());
			};
		g.registerCallback(scan);
		g.registerCallback(sweep);
		auto t0 = std::chrono::steady_clock::now();
		g.start();
		// one scan signal per data packet, fired after the packet is decoded
		while (c.scans.load() < packets) {
			if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(120)) {
				snprintf(err, errlen, "timed out after %lu of %lu packets", c.scans.load(), packets);
				g.stop();
				return -1;
			}
			std::this_thread::sleep_for(std::chrono::microseconds(200));
		}
		auto t1 = std::chrono::steady_clock::now();
		g.stop();
		*seconds = std::chrono::duration<double>(t1 - t0).count();
		std::lock_guard<std::mutex> l(c.m);
		*n_sweeps = (unsigned)c.sweeps.size();
		for (unsigned i = 0; i < c.sweeps.size() && i < max_sweeps; i++)
			sweep_sizes[i] = c.sweeps[i];
		return 0;
	} catch (const std::exception &e) {
		snprintf(err, errlen, "%s", e.what());
	} catch (...) {
		snprintf(err, errlen, "unknown exception");
	}
	return -1;
}
