#!/usr/bin/python3
# Opens the web view in headless Chromium for SECONDS (a user watching), then prints how many
# overlay and view pictures the page loaded. Used by scripts/measure-web-view.sh.
# Usage: open-web-view.py URL SECONDS
import sys, time
from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
o = Options(); o.binary_location = "/usr/bin/chromium"
for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000"]: o.add_argument(a)
d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)
d.get(sys.argv[1]); time.sleep(float(sys.argv[2]))
print("overlay loads", d.execute_script("return window.easyreg.overlayLoads"), "views", d.execute_script("return window.easyreg.viewsLoads"))
d.quit()
